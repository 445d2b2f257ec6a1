"""kinechain.robot."""
