//! Synthetic shapes (placeholder being filled in).
