"""One case of a scenario: scenario + speed + initial condition, its set-up, and each vehicle's wheels.

Every process of a run (the in-process loop, the bridge node, each vehicle node, the monitor)
derives the same case from the same three inputs, so nothing but kinematics and contact forces
has to travel between them. No ROS here: the nodes pass their parameters in.
"""
import numpy as np

from . import coupling
from .config import load_scenario
from .errors import InputError, SimulationError
from .units import quantity
from .vehicles import VehicleComponent

WHERE = "<parameter>"          # what bad speeds and names are blamed on: the caller's parameters


def parse_speed(value, scenario):
    """Speed: '40 mph', '17.9 m/s', a plain number (m/s), or empty for the scenario's first.
    Returns (m/s, label)."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return float(scenario.speeds[0]), str(scenario.speed_labels[0])
    if isinstance(value, bool):
        raise InputError(WHERE, "speed", f"expected a speed, got {value!r}")
    if isinstance(value, (int, float)):
        return quantity(float(value), "speed", (WHERE, "speed"), positive=True), f"{value:g} m/s"
    text = str(value).strip()
    try:
        number = float(text)
    except ValueError:
        return quantity(text, "speed", (WHERE, "speed"), positive=True), text
    return quantity(number, "speed", (WHERE, "speed"), positive=True), f"{number:g} m/s"


def find_ic(scenario, name):
    """The scenario's initial condition called `name` (empty: its first)."""
    if name is None or not str(name).strip():
        return scenario.initial_conditions[0]
    for ic in scenario.initial_conditions:
        if ic.name == str(name):
            return ic
    raise InputError(scenario.file, "initial_conditions",
                     f"no initial condition named {name!r} (known: {', '.join(i.name for i in scenario.initial_conditions)})")


def wheel_counts(fleet):
    """Wheels of each vehicle, in train order."""
    return [int(c) for c in np.bincount(fleet.vehicle, minlength=len(fleet.ids))]


class Case:
    """What every process derives identically from (scenario, speed, initial condition)."""

    def __init__(self, scenario_path, speed=None, ic_name=None):
        if not scenario_path:
            raise InputError(WHERE, "scenario", "no scenario file given (parameter 'scenario')")
        self.scenario = sc = load_scenario(scenario_path)
        self.speed, self.speed_label = parse_speed(speed, sc)
        self.ic = find_ic(sc, ic_name)
        self.setup = coupling.setup(sc, [self.speed])
        self.n_steps = int(self.setup.n_steps[0])
        fleet = self.setup.fleet
        if np.any(np.diff(fleet.vehicle) < 0):
            raise SimulationError("the wheels of each vehicle must be contiguous in the layout")
        counts = wheel_counts(fleet)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        self.wheels = [slice(int(s), int(s + c)) for s, c in zip(starts, counts)]   # each vehicle's wheels
        self.vehicle_ids, self.wheel_counts = list(fleet.ids), counts

    def vehicle_index(self, ref):
        """Index of a vehicle given by id or by index (as a string or int)."""
        ref = str(ref).strip()
        if ref in self.vehicle_ids:
            return self.vehicle_ids.index(ref)
        if ref.lstrip("-").isdigit() and 0 <= int(ref) < len(self.vehicle_ids):
            return int(ref)
        raise InputError(self.scenario.file, "vehicles",
                         f"no vehicle {ref!r} in this scenario (vehicles: {', '.join(self.vehicle_ids)})")

    def vehicle_component(self, indices):
        """The vehicles `indices` as one component (a vehicle node's one, or the bridge node's local
        ones). Of a coupled train it takes the whole fleet's couplers (``VehicleComponent(whole=)``):
        its ``exchange.VehicleEnd`` then exchanges coupler points with the other vehicles' ends."""
        s = self.setup
        indices = np.atleast_1d(np.asarray(indices, np.int64))
        return VehicleComponent(s.fleet.subset(indices, couplers=False), s.layout.subset(indices),
                                self.scenario.solver.integrator, s.dt, s.speeds, self.ic, s.entry_x,
                                whole=(s.fleet, s.layout, indices))

    def coupled(self):
        """{vehicle index: the couplers it takes part in} of every coupled vehicle (couplers.py)."""
        c = self.setup.fleet.couplers
        return {} if c is None else {v: c.of(v).tolist() for v in c.vehicles}

    def vehicle_end(self, indices):
        """The exchange's vehicle end of the vehicles `indices` (refusals name vehicles by id)."""
        from .exchange import VehicleEnd
        return VehicleEnd(self.vehicle_component(indices), self.n_steps,
                          names=[f"vehicle {v}" for v in self.vehicle_ids])

    def exchange(self):
        """The step exchange of this case's bridge with its vehicles, one sender per vehicle (by index)."""
        from .exchange import Exchange
        s = self.setup
        bridge = coupling.BridgeComponent(s.model, s.layout, self.scenario.solver.integrator, s.dt, s.speeds, s.fleet.Mu)
        return Exchange(bridge, self.wheels, s.n_steps, names=[f"vehicle {v}" for v in self.vehicle_ids],
                        rails=s.rails, static_load=s.fleet.static_force)
