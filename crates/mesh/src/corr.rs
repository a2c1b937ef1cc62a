//! corr (in progress).
