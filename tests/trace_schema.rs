//! The trace schema: the file `simulate --trace` writes has the columns of
//! `output::trace::TRACE_COLUMNS` in order, with their units, and docs/plots.md carries the
//! generated table.

mod campaign_common;
use campaign_common::*;

use airdrop_mc::output::trace::{markdown_table, TRACE_COLUMNS};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

#[test]
fn a_written_trace_has_the_table_columns_in_order() {
    let dir = fresh_dir("trace-schema");
    let path = dir.join("t.parquet");
    airdrop_ok(&["simulate", "--trace", path.to_str().unwrap()]);
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&path).unwrap()).unwrap();
    let fields = b.schema().fields().clone();
    assert!(
        fields.len() > TRACE_COLUMNS.len(),
        "danger-point columns follow"
    );
    for (f, (name, unit, _)) in fields.iter().zip(TRACE_COLUMNS) {
        assert_eq!(f.name(), name);
        assert_eq!(
            f.metadata().get("unit").map(String::as_str),
            Some(*unit),
            "{name}"
        );
    }
    for f in &fields[TRACE_COLUMNS.len()..] {
        assert!(f.name().starts_with("danger_"), "{}", f.name());
    }
}

#[test]
fn docs_carry_the_generated_trace_table() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/plots.md")).unwrap();
    let table = markdown_table();
    assert!(doc.contains(&table), "docs/plots.md must contain:\n{table}");
}
