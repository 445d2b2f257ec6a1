"""kinechain.sensing."""
