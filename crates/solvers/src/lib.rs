//! motile-solvers (under construction).
