//! dynsurf-verify: derivative verification, gain-feasibility queries, and the `dynsurf` command.
