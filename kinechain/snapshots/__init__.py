"""kinechain.snapshots."""
