//! The result table (placeholder).
