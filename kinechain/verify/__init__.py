"""kinechain.verify."""
