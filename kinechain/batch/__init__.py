"""kinechain.batch."""
