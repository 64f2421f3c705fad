//! The level loop of a `sampler = "subset"` campaign (see [`crate::rare::subset`]).
