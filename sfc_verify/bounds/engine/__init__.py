"""Branch and bound: the work-budgeted search and the objectives it bounds over boxes."""
