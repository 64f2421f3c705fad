//! `airdrop plot DIR` draws the convergence charts of a campaign with events: one per event
//! (estimate and 95 % Wilson band against the number of runs), as
//! decodable PNGs with ink in them.

mod campaign_common;

use campaign_common::*;

#[test]
fn convergence_charts_for_every_event_and_the_main_quantiles() {
    let base = fresh_dir("plot-convergence");
    let text = format!(
        "{}\n[events]\nstuck = \"status == 'no_exit'\"\nslow = \"departure_time_s > 2.5\"\n",
        heavy_spec_text("plot-convergence", 40, "random", 40)
    );
    let out = run_spec_text(&base, &text);
    let charts = base.join("charts");
    let o = airdrop_ok(&[
        "plot",
        out.to_str().unwrap(),
        "--out",
        charts.to_str().unwrap(),
    ]);
    // 40 runs cannot bound a 0.99-quantile at 95 % (0.99^40 = 67 % > 2.5 %): said, not drawn.
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("convergence_peak_line_tension_n_q0.99: too few values"),
        "{stderr}"
    );
    for name in ["convergence_event_stuck.png", "convergence_event_slow.png"] {
        let img = image::open(charts.join(name))
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .to_rgb8();
        assert_eq!(img.dimensions(), (1200, 800));
        // The band's light blue covers a good part of the plot.
        let band = img
            .pixels()
            .filter(|p| p[2] > 200 && p[0] < 215 && p[0] > 150)
            .count();
        assert!(band > 10_000, "{name}: {band} band pixels");
    }
}
