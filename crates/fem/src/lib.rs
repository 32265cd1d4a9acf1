//! motile-fem (under construction).
