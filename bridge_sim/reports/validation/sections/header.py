"""Title, provenance and inputs."""
from .. import paths
from ..r447 import BRIDGES
from ..runs import SCENARIOS


def data(ctx):
    inputs = []
    for b in BRIDGES:
        sc = ctx.ours[b].sc
        files = [sc.bridge.file, *[tr.train.file for tr in sc.traffic], *(ctx.scen_path[n] for n in SCENARIOS[b])]
        inputs += [(str(paths.rel(f)), paths.sha(f)) for f in dict.fromkeys(map(str, files))]
    return {"script": "scripts/validation_report.py", "results": f"{paths.RESULTS.as_posix()}/",
            "data_file": str(paths.rel(paths.REPORT_DATA)), "data_test": "test/test_validation_data.py",
            "inputs": inputs, "sha_digits": len(inputs[0][1]) if inputs else 0}
