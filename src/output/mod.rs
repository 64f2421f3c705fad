//! Writing results: Parquet tables with units in field metadata, written atomically.
pub mod atomic;
pub mod table;
pub mod trace;
