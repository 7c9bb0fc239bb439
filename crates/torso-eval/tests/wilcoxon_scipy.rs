//! Cross-checks the Wilcoxon signed-rank test against `scipy.stats.wilcoxon` fixtures written
//! by `scripts/eval/wilcoxon_fixtures.py` (n = 1..60; continuous, tied, zero and tied-and-zero
//! differences; every alternative, zero method and method, with and without continuity
//! correction). Tolerance 1e-9 (absolute on p, relative-or-absolute on the statistic and z).

use serde_json::Value;
use std::collections::HashMap;
use torso_eval::wilcoxon::{
    Alternative, Method, Options, WilcoxonError, ZeroMethod, wilcoxon_paired,
};

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

#[test]
fn matches_scipy_fixtures() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/wilcoxon.json"
    ))
    .unwrap();
    let doc: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(doc["scipy_version"], "1.17.1");
    let mut sets: HashMap<&str, (Vec<f64>, Vec<f64>)> = HashMap::new();
    for s in doc["sets"].as_array().unwrap() {
        sets.insert(
            s["name"].as_str().unwrap(),
            (floats(&s["x"]), floats(&s["y"])),
        );
    }
    let cases = doc["cases"].as_array().unwrap();
    assert!(cases.len() > 8000);
    let mut checked = 0;
    let mut by_used: HashMap<&'static str, usize> = HashMap::new();
    let mut failures = Vec::new();
    for c in cases {
        let name = c["set"].as_str().unwrap();
        let (x, y) = &sets[name];
        let opts = Options {
            alternative: match c["alternative"].as_str().unwrap() {
                "two-sided" => Alternative::TwoSided,
                "less" => Alternative::Less,
                "greater" => Alternative::Greater,
                a => panic!("{a}"),
            },
            zero_method: match c["zero_method"].as_str().unwrap() {
                "wilcox" => ZeroMethod::Wilcox,
                "pratt" => ZeroMethod::Pratt,
                "zsplit" => ZeroMethod::Zsplit,
                z => panic!("{z}"),
            },
            method: match c["method"].as_str().unwrap() {
                "auto" => Method::Auto,
                "exact" => Method::Exact,
                "asymptotic" => Method::Approx,
                m => panic!("{m}"),
            },
            correction: c["correction"].as_bool().unwrap(),
        };
        let got = wilcoxon_paired(x, y, opts);
        let all_zero = x.iter().zip(y).all(|(a, b)| a == b);
        let r = match (got, c["pvalue"].as_f64()) {
            (Err(WilcoxonError::AllZero(_)), _) if all_zero => {
                checked += 1;
                continue;
            }
            (Err(e), _) => {
                failures.push(format!("{name} {c}: error {e}"));
                continue;
            }
            (Ok(r), None) => {
                failures.push(format!("{name} {c}: scipy NaN, got {r:?}"));
                continue;
            }
            (Ok(r), Some(p)) => {
                if !close(r.pvalue, p) {
                    failures.push(format!("{name} {c}: p {} vs {p}", r.pvalue));
                }
                r
            }
        };
        let stat = c["statistic"].as_f64().unwrap();
        if !close(r.statistic, stat) {
            failures.push(format!("{name} {c}: statistic {} vs {stat}", r.statistic));
        }
        if let Some(z) = c.get("zstatistic").and_then(Value::as_f64)
            && !opts.correction
        {
            // scipy reports -|z| for two-sided; ours is signed and uncorrected.
            let ours = if opts.alternative == Alternative::TwoSided {
                -r.z.abs()
            } else {
                r.z
            };
            if !close(ours, z) {
                failures.push(format!("{name} {c}: z {ours} vs {z}"));
            }
        }
        if opts.method == Method::Auto {
            *by_used.entry(r.used.distribution()).or_default() += 1;
        }
        checked += 1;
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases differ, first: {:#?}",
        failures.len(),
        cases.len(),
        &failures[..failures.len().min(10)]
    );
    assert_eq!(checked, cases.len());
    // `auto` chose each of the three ways at least a few times.
    for k in ["signed-rank", "permutation", "normal"] {
        assert!(by_used.get(k).copied().unwrap_or(0) > 20, "{by_used:?}");
    }
}
