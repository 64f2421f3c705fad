//! `airdrop report DIR --out report.html`: one self-contained HTML file of a campaign (its
//! identity, run counts by status, the summary with 95 % intervals, the event probabilities and
//! every chart), that opens with no network access: CSS inline, each chart an SVG embedded as a
//! `data:` URI, no script needed to read it.

use crate::file_metadata as keys;
use std::fmt::Write as _;
use std::path::Path;

use base64::Engine as _;
use plotters::prelude::*;

use super::campaign::read_campaign;
use super::data::Table;
use super::{labels, style, PlotOptions};
use crate::campaign::stats::{wilson, MAIN_METRICS, Z95};
use crate::error::Error;
use crate::error::InputError;
use crate::outcome::RunStatus;

/// What the report holds, for the command's message and the tests.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    pub charts: Vec<String>,
    pub notes: Vec<String>,
    pub rows: usize,
}

/// HTML-escape text.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The empirical quantile at `p` of sorted values (the smallest value whose ECDF reaches p).
fn quantile(sorted: &[f64], p: f64) -> f64 {
    let k = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

const CSS: &str = "body{font-family:DejaVu Sans,Verdana,sans-serif;margin:2em auto;max-width:1250px;color:#222}\
h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;margin-top:2em}\
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.25em .6em;text-align:right}\
th{background:#f0f0f0}td.l,th.l{text-align:left}figure{margin:1.5em 0}img{max-width:100%;border:1px solid #ddd}\
figcaption{font-size:.9em;color:#555}.notes li{color:#555}";

/// Write the report of the campaign in `dir` to `out` (atomically: a temporary name, then a
/// rename).
pub fn report(dir: &Path, out: &Path, opts: &PlotOptions) -> Result<Written, Error> {
    if !dir.is_dir() {
        return Err(InputError::new("DIR", dir.display(), "must be a campaign directory").into());
    }
    let table = read_campaign(dir)?;
    if table.rows == 0 {
        return Err(InputError::new(
            "DIR",
            dir.display(),
            "holds no campaign rows (*.parquet parts)",
        )
        .into());
    }
    let plan = super::plan(dir, opts)?;
    style::ensure_fonts();
    let mut html = String::new();
    let md = |k: &str| table.metadata.get(k).cloned().unwrap_or_else(|| "-".into());
    let name = md(keys::CAMPAIGN_NAME);
    let _ = write!(
        html,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>Campaign report: {}</title><style>{CSS}</style></head><body>",
        esc(&name)
    );
    let _ = write!(html, "<h1>Campaign report: {}</h1>", esc(&name));
    html.push_str(&identity(&table, &md)?);
    html.push_str(&summary(&table));
    html.push_str("<h2>Charts</h2>");
    let mut charts = Vec::new();
    let (w, h) = (opts.width_px, opts.height_px);
    for chart in &plan.charts {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
            root.fill(&WHITE).map_err(style::draw_err)?;
            chart.draw_svg(&root)?;
            root.present().map_err(style::draw_err)?;
        }
        let b64 = base64::engine::general_purpose::STANDARD.encode(svg.as_bytes());
        let n = chart.name();
        let _ = write!(
            html,
            "<figure id=\"{n}\"><img class=\"chart\" alt=\"{n}\" width=\"{w}\" height=\"{h}\" src=\"data:image/svg+xml;base64,{b64}\"><figcaption>{n}</figcaption></figure>",
            n = esc(&n)
        );
        charts.push(n);
    }
    if !plan.skipped.is_empty() {
        html.push_str("<h2>Not drawn</h2><ul class=\"notes\">");
        for s in &plan.skipped {
            let _ = write!(html, "<li>{}</li>", esc(s));
        }
        html.push_str("</ul>");
    }
    // Not needed to read the report: marks on the body how many chart images decoded, for a
    // headless browser to check (`scripts/report-check.sh`).
    html.push_str(
        "<script>window.addEventListener('load',function(){var i=document.querySelectorAll('img.chart'),k=0;\
         i.forEach(function(e){if(e.complete&&e.naturalWidth>0)k++});\
         document.body.setAttribute('data-charts-loaded',k+'/'+i.length)});</script>",
    );
    let _ = writeln!(
        html,
        "<p><small>airdrop {} report, {} charts.</small></p></body></html>",
        env!("CARGO_PKG_VERSION"),
        charts.len()
    );
    let tmp = out.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, html)
        .and_then(|()| std::fs::rename(&tmp, out))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::io("writing", out, e)
        })?;
    Ok(Written {
        charts,
        notes: plan.skipped,
        rows: table.rows,
    })
}

fn identity(t: &Table, md: &dyn Fn(&str) -> String) -> Result<String, Error> {
    let mut s = String::from("<h2>Campaign</h2><table>");
    for (label, key) in [
        ("campaign", keys::CAMPAIGN_NAME),
        ("spec file", keys::CAMPAIGN_ORIGIN),
        ("spec hash", keys::SPEC_HASH),
        ("seed", keys::SEED),
        ("sampler", keys::SAMPLER),
        ("runs in the spec", keys::RUNS),
        ("engine version", keys::ENGINE_VERSION),
        ("git revision", keys::GIT_REVISION),
    ] {
        let _ = write!(
            s,
            "<tr><th class=\"l\">{label}</th><td class=\"l\">{}</td></tr>",
            esc(&md(key))
        );
    }
    let _ = write!(
        s,
        "<tr><th class=\"l\">rows read</th><td class=\"l\">{}</td></tr></table>",
        t.rows
    );
    // Runs by status.
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for st in t.str("status").unwrap_or_default() {
        let st = RunStatus::parse_cell(st.as_deref())
            .map_err(|e| InputError::new("status", "", e))?
            .as_str();
        match counts.iter_mut().find(|c| c.0 == st) {
            Some(c) => c.1 += 1,
            None => counts.push((st, 1)),
        }
    }
    counts.sort();
    s.push_str("<table><tr><th class=\"l\">status</th><th>runs</th></tr>");
    for (st, n) in counts {
        let _ = write!(s, "<tr><td class=\"l\">{}</td><td>{n}</td></tr>", esc(st));
    }
    s.push_str("</table>");
    Ok(s)
}

fn summary(t: &Table) -> String {
    let mut s = String::from(
        "<h2>Events</h2><table><tr><th class=\"l\">event</th><th>runs with it</th><th>runs where defined</th><th>probability</th><th>95 % Wilson interval</th></tr>",
    );
    let sail = t.bool("line_sail").unwrap_or_default();
    let clearance = t.f64("danger_clearance_m").unwrap_or_default();
    let events: [(&str, Vec<Option<bool>>); 2] = [
        ("line sail (line_sail)", sail),
        (
            "danger-point strike (danger_clearance_m < 0)",
            clearance.iter().map(|c| c.map(|c| c < 0.0)).collect(),
        ),
    ];
    for (name, v) in events {
        let known = v.iter().flatten().count() as u64;
        let hits = v.iter().flatten().filter(|b| **b).count() as u64;
        match wilson(hits, known, Z95) {
            Some((lo, hi)) => {
                let _ = write!(
                    s,
                    "<tr><td class=\"l\">{name}</td><td>{hits}</td><td>{known}</td><td>{:.4}</td><td>[{lo:.4}, {hi:.4}]</td></tr>",
                    hits as f64 / known as f64
                );
            }
            None => {
                let _ = write!(
                    s,
                    "<tr><td class=\"l\">{name}</td><td>0</td><td>0</td><td>-</td><td>-</td></tr>"
                );
            }
        }
    }
    s.push_str("</table>");
    s.push_str(
        "<h2>Summary</h2><p>Exact empirical quantiles of the rows; the mean with its 95 % interval (mean +- 1.96 s / sqrt(n)).</p>\
         <table><tr><th class=\"l\">output</th><th>n</th><th>mean</th><th>95 % interval of the mean</th><th>p5</th><th>p50</th><th>p95</th></tr>",
    );
    for m in MAIN_METRICS {
        let mut v: Vec<f64> = t
            .f64(m)
            .unwrap_or_default()
            .into_iter()
            .flatten()
            .filter(|x| x.is_finite())
            .collect();
        if v.is_empty() {
            let _ = write!(
                s,
                "<tr><td class=\"l\">{m}</td><td>0</td><td colspan=\"5\">no values</td></tr>"
            );
            continue;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let sd = if v.len() > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        let half = Z95 * sd / n.sqrt();
        let f = labels::num;
        let _ = write!(
            s,
            "<tr><td class=\"l\">{m} [{}]</td><td>{}</td><td>{}</td><td>[{}, {}]</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&labels::unit_display(&t.unit(m))),
            v.len(),
            f(mean),
            f(mean - half),
            f(mean + half),
            f(quantile(&v, 0.05)),
            f(quantile(&v, 0.5)),
            f(quantile(&v, 0.95)),
        );
    }
    s.push_str("</table>");
    s
}
