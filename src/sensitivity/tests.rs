//! Estimators on plain arrays against analytic values.

use super::sobol::analytic::*;
use super::*;
use crate::campaign::saltelli::Design;

fn value<'a>(rows: &'a [Row], input: &str, m: Measure) -> &'a Row {
    rows.iter()
        .find(|r| r.input == input && r.measure == m)
        .unwrap_or_else(|| panic!("no {input} {m:?}"))
}

fn uniforms(n: usize, seed: u64) -> Vec<f64> {
    use rand::Rng;
    let mut r = crate::rng::xoshiro(seed);
    (0..n).map(|_| r.random::<f64>()).collect()
}

/// y = 1 x1 + 2 x2 + 3 x3 with independent uniforms: SRC_i^2 are the variance shares c_i^2 / 14.
/// The estimate's standard error at n = 20000 is about 0.005 (1/sqrt(n) scale); 0.02 is four of them.
#[test]
fn linear_model_src_squares_are_the_variance_shares() {
    let n = 20_000;
    let x: Vec<Vec<f64>> = (0..3).map(|k| uniforms(n, 100 + k)).collect();
    let c = [1.0, 2.0, 3.0];
    let y: Vec<Option<f64>> = (0..n)
        .map(|i| Some((0..3).map(|k| c[k] * x[k][i]).sum()))
        .collect();
    let names = ["x1", "x2", "x3"];
    let inputs: Vec<Input> = (0..3)
        .map(|k| Input {
            name: names[k],
            values: &x[k],
        })
        .collect();
    let rows = correlations(
        &inputs,
        "y",
        &y,
        Options {
            replicates: 50,
            seed: 1,
        },
    );
    let total: f64 = c.iter().map(|c| c * c).sum();
    for k in 0..3 {
        let src = value(&rows, names[k], Measure::Src).value.unwrap();
        assert!((src * src - c[k] * c[k] / total).abs() < 0.02, "{k}: {src}");
        let r = value(&rows, names[k], Measure::Src);
        assert!(r.low.unwrap() <= src && src <= r.high.unwrap());
    }
    assert!((value(&rows, MODEL_INPUT, Measure::SrcR2).value.unwrap() - 1.0).abs() < 1e-9);
}

#[test]
fn constant_input_and_undefined_outputs_are_noted_not_nan() {
    let n = 200;
    let a = uniforms(n, 1);
    let fixed = vec![2.5; n];
    let y: Vec<Option<f64>> = (0..n)
        .map(|i| (i % 10 != 0).then_some(a[i] * 3.0))
        .collect();
    let inputs = [
        Input {
            name: "a",
            values: &a,
        },
        Input {
            name: "fixed",
            values: &fixed,
        },
    ];
    let rows = correlations(
        &inputs,
        "y",
        &y,
        Options {
            replicates: 20,
            seed: 1,
        },
    );
    for r in &rows {
        assert_eq!((r.n, r.excluded), (180, 20));
        assert!(r.value.is_none_or(f64::is_finite));
        if r.input == "fixed" {
            assert_eq!(r.value, None);
            assert_eq!(r.note.as_deref(), Some("the input is constant"));
        }
    }
    assert!((value(&rows, "a", Measure::Spearman).value.unwrap() - 1.0).abs() < 1e-12);
    let flat = vec![Some(1.0); n];
    let rows = correlations(&inputs, "y", &flat, Options::default());
    assert!(rows
        .iter()
        .all(|r| r.value.is_none() && r.note.as_deref() == Some("the output is constant")));
}

/// Coverage of the 95 % bootstrap intervals of the Ishigami indices over 50 seeded designs
/// (N = 512 base points each): each interval must cover the analytic index in at least 85 % of
/// them. With a true 95 % coverage, 43 or more of 50 fails with probability below 1e-3
/// (binomial), so the bound is not met by luck.
#[test]
fn ishigami_bootstrap_intervals_cover_the_analytic_indices() {
    let layout = Layout {
        d: 3,
        second_order: true,
    };
    let (s1, st, s13) = ishigami_indices(7.0, 0.1);
    let pi = std::f64::consts::PI;
    let names = ["x1", "x2", "x3"];
    let truth: Vec<(String, Measure, f64)> = (0..3)
        .flat_map(|i| {
            [
                (names[i].to_string(), Measure::SobolFirst, s1[i]),
                (names[i].to_string(), Measure::SobolTotal, st[i]),
            ]
        })
        .chain([
            ("x1,x2".to_string(), Measure::SobolSecond, 0.0),
            ("x1,x3".to_string(), Measure::SobolSecond, s13),
            ("x2,x3".to_string(), Measure::SobolSecond, 0.0),
        ])
        .collect();
    let mut covered = vec![0u32; truth.len()];
    let reps = 50;
    for rep in 0..reps {
        let design = Design::new(layout, 512, 1000 + rep);
        let mut u = [0.0; 3];
        let y: Vec<Option<f64>> = (0..design.runs())
            .map(|r| {
                design.unit_point(r, &mut u);
                let x = u.map(|u| -pi + 2.0 * pi * u);
                Some(ishigami(&x, 7.0, 0.1))
            })
            .collect();
        let rows = sobol_indices(
            layout,
            &names,
            "y",
            &y,
            Options {
                replicates: 200,
                seed: rep,
            },
        );
        for (t, c) in truth.iter().zip(covered.iter_mut()) {
            let r = value(&rows, &t.0, t.1);
            if r.low.unwrap() <= t.2 && t.2 <= r.high.unwrap() {
                *c += 1;
            }
        }
    }
    for (t, c) in truth.iter().zip(&covered) {
        eprintln!("coverage {} {:?}: {c}/{reps}", t.0, t.1);
        assert!(
            *c as f64 >= 0.85 * reps as f64,
            "{} {:?}: {c}/{reps}",
            t.0,
            t.1
        );
    }
}

#[test]
fn regional_ranks_the_input_that_decides_the_event() {
    let n = 2000;
    let a = uniforms(n, 5);
    let b = uniforms(n, 6);
    let e: Vec<Option<bool>> = (0..n)
        .map(|i| if i == 0 { None } else { Some(a[i] > 0.7) })
        .collect();
    let inputs = [
        Input {
            name: "b",
            values: &b,
        },
        Input {
            name: "a",
            values: &a,
        },
    ];
    let rows = regional(&inputs, "high_a", &e);
    assert_eq!(rows[0].input, "a");
    assert_eq!(rows[0].measure, Measure::KsDistance);
    assert!(rows[0].value.unwrap() > 0.9);
    assert!(rows[1].value.unwrap() < 1e-10);
    assert_eq!(rows[0].excluded, 1);
    let p_b = rows
        .iter()
        .find(|r| r.input == "b" && r.measure == Measure::KsPValue)
        .unwrap();
    assert!(p_b.value.unwrap() > 0.001);
}
