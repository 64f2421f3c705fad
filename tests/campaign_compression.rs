//! Parts are Zstandard-compressed unless `[output] compression = "none"`; the rows do not
//! depend on it (same table, same spec hash), and the files shrink.

mod campaign_common;

use std::fs::File;
use std::process::Command;

use campaign_common::*;
use parquet::basic::Compression;
use parquet::file::reader::{FileReader, SerializedFileReader};

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

fn codecs_and_bytes(dir: &std::path::Path) -> (Vec<Compression>, u64) {
    let mut codecs = Vec::new();
    let mut bytes = 0;
    for name in parquet_files(dir) {
        let p = dir.join(&name);
        bytes += std::fs::metadata(&p).unwrap().len();
        let r = SerializedFileReader::new(File::open(&p).unwrap()).unwrap();
        for rg in r.metadata().row_groups() {
            codecs.extend(rg.columns().iter().map(|c| c.compression()));
        }
    }
    (codecs, bytes)
}

#[test]
fn parts_are_zstd_by_default_and_the_rows_do_not_depend_on_it() {
    let base = fresh_dir("compression");
    let text = heavy_spec_text("compression", 120, "random", 120);
    let mut hashes = Vec::new();
    let mut sizes = Vec::new();
    for (tag, extra) in [("default", ""), ("none", "compression = \"none\"\n")] {
        let spec = base.join(format!("{tag}.toml"));
        std::fs::write(
            &spec,
            text.replace("[output]\n", &format!("[output]\n{extra}")),
        )
        .unwrap();
        let out = base.join(tag);
        let ok = Command::new(BIN)
            .args(["run", spec.to_str().unwrap(), "--quiet", "--out"])
            .arg(&out)
            .status()
            .unwrap();
        assert!(ok.success());
        let (codecs, bytes) = codecs_and_bytes(&out);
        let want = if tag == "default" {
            |c: &Compression| matches!(c, Compression::ZSTD(_))
        } else {
            |c: &Compression| *c == Compression::UNCOMPRESSED
        };
        assert!(
            !codecs.is_empty() && codecs.iter().all(want),
            "{tag}: {codecs:?}"
        );
        hashes.push(table_hash(&out));
        sizes.push(bytes);
    }
    assert_eq!(hashes[0], hashes[1], "the codec changed the rows");
    assert!(
        sizes[0] < sizes[1],
        "zstd {} B is not smaller than none {} B",
        sizes[0],
        sizes[1]
    );
}

#[test]
fn an_unknown_codec_is_refused_naming_the_key() {
    let base = fresh_dir("compression-bad");
    let spec = base.join("bad.toml");
    std::fs::write(
        &spec,
        heavy_spec_text("compression-bad", 4, "random", 2)
            .replace("[output]\n", "[output]\ncompression = \"lz4\"\n"),
    )
    .unwrap();
    let o = Command::new(BIN)
        .args(["run", spec.to_str().unwrap(), "--out"])
        .arg(base.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("compression") && err.contains("lz4"), "{err}");
    assert!(
        !base.join("out").exists(),
        "a refused run wrote its directory"
    );
}

/// The figures of docs/performance.md: wall time of the writer per row (one part of 512 real
/// rows of the built-in campaign, written by `write_part`: columns, checksum, Parquet encoding,
/// fsync and rename; best of 7) and bytes per row, for each codec. Run by hand:
/// `cargo test --release --test campaign_compression -- --ignored --nocapture`.
#[test]
#[ignore]
fn writer_cost_and_bytes_per_row_of_real_rows() {
    use airdrop_mc::campaign::checksum;
    use airdrop_mc::campaign::engine::evaluate_row;
    use airdrop_mc::campaign::output::{self, columns};
    use airdrop_mc::campaign::spec::Compression as Codec;
    use airdrop_mc::campaign::{CampaignSpec, Kind, Physics, Shard};
    use airdrop_mc::output::table;
    let mut spec = CampaignSpec::builtin().unwrap();
    let sampler = spec.sampler();
    let mut rows: Vec<_> = (0..512)
        .map(|id| evaluate_row(&spec, &sampler, &Physics, id, Kind::Runs))
        .collect();
    let dir = fresh_dir("writer-cost");
    for codec in [Codec::Zstd, Codec::None] {
        spec.output.compression = codec;
        let mut best = std::time::Duration::MAX;
        let mut bytes = 0;
        for _ in 0..7 {
            let t = std::time::Instant::now();
            let p = output::write_part(&dir, &spec, Kind::Runs, Shard::WHOLE, &mut rows).unwrap();
            best = best.min(t.elapsed());
            bytes = std::fs::metadata(&p).unwrap().len();
        }
        println!(
            "{codec:?}: {:.1} us/row, {:.0} bytes/row",
            best.as_secs_f64() * 1e6 / rows.len() as f64,
            bytes as f64 / rows.len() as f64
        );
    }
    let cols = columns(&spec.dims, &spec.events, &rows, Kind::Runs, false);
    let batch = table::record_batch(&cols, table::schema(&cols, &[])).unwrap();
    let mut best = std::time::Duration::MAX;
    for _ in 0..7 {
        let t = std::time::Instant::now();
        checksum::of_batch(&batch).unwrap();
        best = best.min(t.elapsed());
    }
    println!(
        "checksum: {:.2} us/row",
        best.as_secs_f64() * 1e6 / rows.len() as f64
    );
}

/// Parts rewritten with snappy (pyarrow's and Spark's default codec) by the parquet crate, their
/// footer metadata kept, are read by `status` as the same rows (rows, content hash) and merged
/// by `merge`: the engine reads the codec.
#[test]
fn snappy_parts_are_read_by_status_and_merge() {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    use parquet::arrow::ArrowWriter;
    use parquet::file::properties::WriterProperties;

    let base = fresh_dir("compression-snappy");
    let out = run_spec_text(
        &base,
        &heavy_spec_text("compression-snappy", 60, "random", 20),
    );
    let snappy = base.join("snappy");
    std::fs::create_dir_all(&snappy).unwrap();
    for name in parquet_files(&out) {
        let b =
            ParquetRecordBatchReaderBuilder::try_new(File::open(out.join(&name)).unwrap()).unwrap();
        let kv: Vec<_> = b
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .cloned()
            .unwrap_or_default()
            .into_iter()
            .filter(|kv| kv.key != "ARROW:schema")
            .collect();
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata(Some(kv))
            .build();
        let schema = b.schema().clone();
        let mut w = ArrowWriter::try_new(
            File::create(snappy.join(&name)).unwrap(),
            schema,
            Some(props),
        )
        .unwrap();
        for batch in b.build().unwrap() {
            w.write(&batch.unwrap()).unwrap();
        }
        w.close().unwrap();
    }
    let (codecs, _) = codecs_and_bytes(&snappy);
    assert!(
        !codecs.is_empty() && codecs.iter().all(|c| *c == Compression::SNAPPY),
        "{codecs:?}"
    );
    let status = |dir: &std::path::Path| -> serde_json::Value {
        let o = airdrop_ok(&["status", dir.to_str().unwrap(), "--json"]);
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let (want, got) = (status(&out), status(&snappy));
    assert_eq!(got["rows"], 60);
    assert_eq!(got["content_sha256"], want["content_sha256"]);
    let merged = base.join("merged.parquet");
    airdrop_ok(&[
        "merge",
        snappy.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(status(&merged)["content_sha256"], want["content_sha256"]);
}
