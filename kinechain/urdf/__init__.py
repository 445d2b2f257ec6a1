"""kinechain.urdf."""
