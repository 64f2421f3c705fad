//! Reading a campaign's inputs and outputs (placeholder).
