//! dynsurf-runtime: the dynamic surface controller, plant, trim, references and scenarios.
