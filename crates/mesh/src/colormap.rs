//! Scalar fields to vertex colours (placeholder being filled in).
