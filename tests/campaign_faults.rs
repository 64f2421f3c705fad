//! Faults: failed runs get their rows and the campaign goes on; a write failure (disk full) stops
//! with a clear error and leaves readable parts that --resume completes; directory rules.

mod campaign_common;

use airdrop_mc::campaign::engine::evaluate_physics;
use airdrop_mc::campaign::output::Cell;
use airdrop_mc::campaign::{run_campaign, Engine, Options, Physics, Shard};
use airdrop_mc::error::Error;
use airdrop_mc::error::InputError;
use airdrop_mc::run::Workspace;
use airdrop_mc::scenario::{paths, Scenario};
use airdrop_mc::summary::Summary;
use campaign_common::*;

/// The physics, except that the builder also refuses friction above 0.09 (a model rule of the
/// test's own, which refuses a known share of the draws), and run 5's seed panics.
struct Refusing {
    panic_seed: u64,
}

impl Engine for Refusing {
    fn evaluate(&self, s: &Scenario, seed: u64, ws: &mut Workspace) -> Summary {
        let mu = paths::get_f64(s, "bay.friction").unwrap();
        if mu > 0.09 {
            let e = InputError::new("bay.friction", mu, "must be <= 0.09 (test hook)");
            return airdrop_mc::campaign::engine::failed_summary(e.to_string());
        }
        if seed == self.panic_seed {
            panic!("synthetic bug");
        }
        evaluate_physics(s, seed, ws, None)
    }
}

#[test]
fn failed_runs_get_their_rows_and_the_campaign_goes_on() {
    let s = spec(&heavy_spec_text("faults-refused", 30, "lhs", 7));
    let sampler = s.sampler();
    let engine = Refusing {
        panic_seed: sampler.run_seed(5),
    };
    let dir = fresh_dir("faults-refused");
    let r = run_campaign(&s, &Options::new(&dir), &engine).unwrap();
    assert!(r.manifest.complete);
    let (names, rows) = read_dir_table(&dir);
    assert_eq!(rows.len(), 30);
    let col = |n: &str| names.iter().position(|x| x == n).unwrap();
    let mut refused = 0;
    for row in &rows {
        let Cell::I64(id) = row[col("run_id")] else {
            panic!()
        };
        let mu = row[col("bay_friction")].f64().unwrap();
        let err = match &row[col("error")] {
            Cell::Str(e) => e.clone(),
            _ => String::new(),
        };
        if mu > 0.09 {
            refused += 1;
            assert_eq!(row[col("status")], Cell::Str("failed".into()));
            assert!(
                err.contains("bay.friction") && err.contains("<= 0.09"),
                "{err}"
            );
        } else if id == 5 {
            assert_eq!(row[col("status")], Cell::Str("failed".into()));
            assert!(
                err.contains("panic") && err.contains("synthetic bug"),
                "{err}"
            );
        }
    }
    assert!(
        refused > 0 && refused < 30,
        "the hook refuses some draws: {refused}"
    );
    assert_eq!(r.stats.rows, 30);
    assert_eq!(r.stats.status_counts.values().sum::<u64>(), 30);
}

#[test]
fn disk_full_stops_cleanly_and_resume_finishes() {
    let s = spec(&heavy_spec_text("faults-full", 40, "random", 6));
    let reference = fresh_dir("faults-full-ref");
    run_campaign(&s, &Options::new(&reference), &Physics).unwrap();

    let dir = fresh_dir("faults-full");
    let mut o = Options::new(&dir);
    o.test_hooks.fail_writing_part = Some(2);
    let e = run_campaign(&s, &o, &Physics).unwrap_err();
    let msg = e.report();
    assert!(matches!(e, Error::Write { .. }), "{msg}");
    assert_eq!(e.exit_code(), 1);
    // The cause is kept, not flattened: the io::Error the write failed with.
    let cause = std::error::Error::source(&e)
        .and_then(|c| c.downcast_ref::<std::io::Error>())
        .expect("the io::Error is the source");
    assert_eq!(cause.kind(), std::io::ErrorKind::StorageFull, "{msg}");
    assert!(
        msg.contains("No space left") && msg.contains(&dir.display().to_string()),
        "{msg}"
    );
    assert!(msg.contains("--resume"), "{msg}");
    // What was written stays readable: two whole parts.
    let (_, rows) = read_dir_table(&dir);
    assert_eq!(rows.len(), 12);

    // Without --resume the directory is refused, naming it.
    let e = run_campaign(&s, &Options::new(&dir), &Physics).unwrap_err();
    match &e {
        Error::Input(ie) => {
            assert!(ie.path.contains(&dir.display().to_string()), "{e}");
            assert!(ie.rule.contains("--resume"), "{e}");
        }
        _ => panic!("expected a refusal: {e}"),
    }
    let mut o = Options::new(&dir);
    o.resume = true;
    let r = run_campaign(&s, &o, &Physics).unwrap();
    assert_eq!(r.ran, 28);
    assert_eq!(r.already_done, 12);
    assert!(r.manifest.complete);
    assert_eq!(table_hash(&dir), table_hash(&reference));

    // A complete campaign is not run again (with or without --resume) and nothing is written.
    let before = parquet_files(&dir);
    let r = run_campaign(&s, &Options::new(&dir), &Physics).unwrap();
    assert!(r.was_complete && r.ran == 0);
    assert_eq!(parquet_files(&dir), before);
}

#[test]
fn shards_share_a_directory_but_not_a_shard() {
    let s = spec(&heavy_spec_text("faults-shards", 20, "lhs", 3));
    let dir = fresh_dir("faults-shards");
    let mut o = Options::new(&dir);
    o.shard = Shard { k: 2, n: 3 };
    o.test_hooks.fail_writing_part = Some(1);
    assert!(run_campaign(&s, &o, &Physics).is_err());
    // Shard 1/3 may start beside the interrupted shard 2/3 ...
    let mut o1 = Options::new(&dir);
    o1.shard = Shard { k: 1, n: 3 };
    run_campaign(&s, &o1, &Physics).unwrap();
    // ... but shard 2/3 again without --resume is refused, and the unsharded run too.
    o.test_hooks.fail_writing_part = None;
    assert!(matches!(
        run_campaign(&s, &o, &Physics),
        Err(Error::Input(_))
    ));
    assert!(matches!(
        run_campaign(&s, &Options::new(&dir), &Physics),
        Err(Error::Input(_))
    ));
    o.resume = true;
    run_campaign(&s, &o, &Physics).unwrap();
    let mut o3 = Options::new(&dir);
    o3.shard = Shard { k: 3, n: 3 };
    run_campaign(&s, &o3, &Physics).unwrap();
    assert_eq!(run_ids(&dir), (0..20).collect::<Vec<_>>());
}

#[test]
fn another_campaign_or_foreign_files_are_refused() {
    let a = spec(&heavy_spec_text("faults-other", 10, "lhs", 4));
    let b = spec(&heavy_spec_text("faults-other", 10, "lhs", 4).replace("seed = 77", "seed = 78"));
    // The same LHS campaign with another run count: refused, saying why it cannot grow.
    let c = spec(&heavy_spec_text("faults-other", 11, "lhs", 4));
    let dir = fresh_dir("faults-other");
    run_campaign(&a, &Options::new(&dir), &Physics).unwrap();
    for resume in [false, true] {
        let mut o = Options::new(&dir);
        o.resume = resume;
        let e = run_campaign(&b, &o, &Physics).unwrap_err();
        assert!(e.to_string().contains("different campaign"), "{e}");
        assert!(e.to_string().contains(&dir.display().to_string()), "{e}");
        let e = run_campaign(&c, &o, &Physics).unwrap_err();
        assert!(matches!(e, Error::Input(_)), "{e:?}");
        assert!(e.to_string().contains("cannot grow"), "{e}");
    }
    let dir2 = fresh_dir("faults-foreign");
    std::fs::write(dir2.join("mine.parquet"), b"not ours").unwrap();
    let e = run_campaign(&a, &Options::new(&dir2), &Physics).unwrap_err();
    assert!(e.to_string().contains("mine.parquet"), "{e}");
}

#[test]
fn unwritable_directory_is_a_clear_error() {
    let s = spec(&heavy_spec_text("faults-unwritable", 4, "lhs", 4));
    let base = fresh_dir("faults-unwritable");
    let file = base.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let e = run_campaign(&s, &Options::new(file.join("sub")), &Physics).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    let cause = std::error::Error::source(&e)
        .and_then(|c| c.downcast_ref::<std::io::Error>())
        .expect("the io::Error is the source");
    assert_eq!(e.report(), format!("{e}: {cause}"));
    assert!(
        e.to_string().contains("cannot create the output directory"),
        "{e}"
    );
}

/// Three shards running at the same time in one directory give the unsharded table.
#[test]
fn concurrent_shards_in_one_directory() {
    let s = spec(&heavy_spec_text("faults-concurrent", 30, "sobol", 4));
    let whole = fresh_dir("faults-concurrent-whole");
    run_campaign(&s, &Options::new(&whole), &Physics).unwrap();
    let dir = fresh_dir("faults-concurrent");
    std::thread::scope(|sc| {
        for k in 1..=3 {
            let (s, dir) = (&s, &dir);
            sc.spawn(move || {
                let mut o = Options::new(dir);
                o.shard = Shard { k, n: 3 };
                o.threads = Some(1);
                run_campaign(s, &o, &Physics).unwrap_or_else(|e| panic!("shard {k}: {e}"));
            });
        }
    });
    assert_eq!(table_hash(&dir), table_hash(&whole));
}

/// A second process on the same shard is refused while the first holds the shard lock.
#[test]
fn one_process_per_shard() {
    let s = spec(&heavy_spec_text("faults-lock", 4, "lhs", 4));
    let dir = fresh_dir("faults-lock");
    let lock = std::fs::File::create(dir.join(format!(".lock-part-{}-s1of1", s.hash8()))).unwrap();
    lock.try_lock().unwrap(); // stands for another process running shard 1/1
    let e = run_campaign(&s, &Options::new(&dir), &Physics).unwrap_err();
    assert!(e.to_string().contains("another airdrop process"), "{e}");
    drop(lock);
    run_campaign(&s, &Options::new(&dir), &Physics).unwrap();
}
