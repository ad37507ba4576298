"""ROS 2 wrapping of the core components: thin nodes that translate messages, no physics."""
