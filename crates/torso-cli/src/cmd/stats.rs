//! `torso stats`: statistics for user studies. `wilcoxon` runs the Wilcoxon signed-rank test on
//! two files paired by row (scipy 1.17.1 semantics), `sus` scores System Usability Scale
//! questionnaires and `preference` counts the experiment-specific questions (SPEC §5).

use crate::inputs::Format;
use anyhow::{Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use serde_json::json;
use std::path::{Path, PathBuf};
use torso_eval::EvalError;
use torso_eval::csvio::Table;
use torso_eval::wilcoxon::{self, Alternative, Method, Options, WilcoxonResult, ZeroMethod};

/// `torso stats` subcommands.
#[derive(Subcommand)]
pub enum StatsCmd {
    /// Wilcoxon signed-rank test of X against Y, paired by row (d = x - y).
    Wilcoxon(WilcoxonArgs),
    /// Score SUS questionnaires (columns participant,q1..q10; answers 1-5), with the mean
    /// and SD per interface and task.
    Sus(SusArgs),
    /// Count the experiment-specific preference questions (`participant,interface[,task],q1..qK`).
    Preference(PreferenceArgs),
}

/// `--alternative`.
#[derive(ValueEnum, Clone, Copy, Debug, Default)]
pub enum AltArg {
    /// d is not symmetric about 0.
    #[default]
    TwoSided,
    /// x tends to be smaller than y.
    Less,
    /// x tends to be larger than y.
    Greater,
}

/// `--zero-method`.
#[derive(ValueEnum, Clone, Copy, Debug, Default)]
pub enum ZeroArg {
    /// Drop zero differences.
    #[default]
    Wilcox,
    /// Rank zeros, leave them out of the sums.
    Pratt,
    /// Rank zeros, split their ranks between the sums.
    Zsplit,
}

/// `--method`.
#[derive(ValueEnum, Clone, Copy, Debug, Default)]
pub enum MethodArg {
    /// scipy's rule: n > 50 approx; no ties/zeros exact; n <= 13 permutation; else approx.
    #[default]
    Auto,
    /// Signed-rank distribution of n distinct ranks (conservative rounding with ties/zeros).
    Exact,
    /// Exact distribution over all sign flips of the observed ranks (handles ties and zeros).
    Permutation,
    /// Normal approximation with tie correction.
    #[value(alias = "asymptotic")]
    Approx,
}

/// Test options shared by `stats wilcoxon` and `eval study`.
#[derive(Args, Clone, Debug)]
pub struct TestArgs {
    /// Alternative hypothesis about d = x - y.
    #[arg(long, value_enum, default_value_t = AltArg::TwoSided)]
    pub alternative: AltArg,
    /// Treatment of zero differences.
    #[arg(long, value_enum, default_value_t = ZeroArg::Wilcox)]
    pub zero_method: ZeroArg,
    /// How the p-value is computed.
    #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
    pub method: MethodArg,
    /// Continuity correction (normal approximation only).
    #[arg(long)]
    pub correction: bool,
}

impl TestArgs {
    /// The library options.
    pub fn options(&self) -> Options {
        Options {
            alternative: match self.alternative {
                AltArg::TwoSided => Alternative::TwoSided,
                AltArg::Less => Alternative::Less,
                AltArg::Greater => Alternative::Greater,
            },
            zero_method: match self.zero_method {
                ZeroArg::Wilcox => ZeroMethod::Wilcox,
                ZeroArg::Pratt => ZeroMethod::Pratt,
                ZeroArg::Zsplit => ZeroMethod::Zsplit,
            },
            method: match self.method {
                MethodArg::Auto => Method::Auto,
                MethodArg::Exact => Method::Exact,
                MethodArg::Permutation => Method::Permutation,
                MethodArg::Approx => Method::Approx,
            },
            correction: self.correction,
        }
    }

    /// A one-line description for reports.
    pub fn describe(&self) -> String {
        format!(
            "alternative {}, zero method {}, method {}{}",
            self.alternative
                .to_possible_value()
                .map_or(String::new(), |v| v.get_name().to_string()),
            self.zero_method
                .to_possible_value()
                .map_or(String::new(), |v| v.get_name().to_string()),
            self.method
                .to_possible_value()
                .map_or(String::new(), |v| v.get_name().to_string()),
            if self.correction {
                ", continuity correction"
            } else {
                ""
            }
        )
    }
}

/// Arguments of `torso stats wilcoxon`.
#[derive(Args)]
pub struct WilcoxonArgs {
    /// First sample (CSV with a header).
    #[arg(long, value_name = "X.csv")]
    x: PathBuf,
    /// Second sample, paired with X by row.
    #[arg(long, value_name = "Y.csv")]
    y: PathBuf,
    /// Column to use in both files; may be omitted when each file has a single column.
    #[arg(long, value_name = "NAME")]
    column: Option<String>,
    #[command(flatten)]
    test: TestArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Arguments of `torso stats sus`.
#[derive(Args)]
pub struct SusArgs {
    /// Answers: participant,q1..q10 (1-5), one questionnaire per row.
    #[arg(value_name = "ANSWERS.csv")]
    answers: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Arguments of `torso stats preference`.
#[derive(Args)]
pub struct PreferenceArgs {
    /// Answers: `participant,interface[,task],q1..qK` (1-5), one row per participant and interface.
    #[arg(value_name = "ANSWERS.csv")]
    answers: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Runs a `torso stats` subcommand.
pub fn run(cmd: StatsCmd) -> Result<()> {
    match cmd {
        StatsCmd::Wilcoxon(a) => run_wilcoxon(a),
        StatsCmd::Sus(a) => run_sus(a),
        StatsCmd::Preference(a) => run_preference(a),
    }
}

/// One sample: its values and, when the file has a `participant` column, the ids by row.
struct Sample {
    values: Vec<f64>,
    participants: Option<Vec<String>>,
    table: Table,
}

fn sample(path: &Path, column: Option<&str>) -> Result<Sample, EvalError> {
    let t = Table::read(path)?;
    // Without --column the sample is the one column besides `participant`.
    let data: Vec<&String> = t.headers.iter().filter(|h| *h != "participant").collect();
    let name = match column {
        Some(c) => c.to_string(),
        None if data.len() == 1 => data[0].clone(),
        None => {
            return Err(t.file_error(format!(
                "{} columns besides `participant` ({}): choose one with --column",
                data.len(),
                data.iter()
                    .map(|h| h.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    };
    let values = t.numbers(&name)?;
    if values.is_empty() {
        return Err(t.file_error("no values (only a header)"));
    }
    let participants = if name != "participant" && t.has("participant") {
        let c = t.column("participant")?;
        Some(
            (0..t.rows.len())
                .map(|i| t.cell(i, c).to_string())
                .collect(),
        )
    } else {
        None
    };
    Ok(Sample {
        values,
        participants,
        table: t,
    })
}

/// The JSON form of a test result.
pub fn result_json(r: &WilcoxonResult) -> serde_json::Value {
    json!({
        "statistic": r.statistic,
        "pvalue": r.pvalue,
        "method": r.used.kind(),
        "distribution": r.used.distribution(),
        "n": r.n,
        "zeros": r.zeros,
        "ties": r.ties,
        "r_plus": r.r_plus,
        "r_minus": r.r_minus,
        "z": finite(r.z),
        "effect_size_r": finite(r.effect_size_r),
    })
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn run_wilcoxon(a: WilcoxonArgs) -> Result<()> {
    let xs = sample(&a.x, a.column.as_deref())?;
    let ys = sample(&a.y, a.column.as_deref())?;
    let (x, y) = (&xs.values, &ys.values);
    if x.len() != y.len() {
        return Err(EvalError::Mismatch {
            first: a.x.clone(),
            second: a.y.clone(),
            message: format!(
                "{} rows against {} rows: a paired test needs one row per pair in each file",
                x.len(),
                y.len()
            ),
        }
        .into());
    }
    // Both files name participants: the pairs must be the same people, row by row.
    if let (Some(px), Some(py)) = (&xs.participants, &ys.participants)
        && let Some(i) = (0..px.len()).find(|&i| px[i] != py[i])
    {
        return Err(ys
            .table
            .error(
                i,
                "participant",
                format!(
                    "`{}` is paired with `{}` in row {} of {}: rows must pair the same participant",
                    py[i],
                    px[i],
                    i + 1,
                    a.x.display()
                ),
            )
            .into());
    }
    let r = match wilcoxon::wilcoxon_paired(x, y, a.test.options()) {
        Ok(r) => r,
        Err(e) => bail!("{} and {}: {e}", a.x.display(), a.y.display()),
    };
    match a.format {
        Format::Json => println!("{}", result_json(&r)),
        Format::Table => {
            println!(
                "Wilcoxon signed-rank test, d = x - y ({})",
                a.test.describe()
            );
            println!("  statistic W    {}", r.statistic);
            println!(
                "  p-value        {:.6}  {}",
                r.pvalue,
                torso_eval::stats::stars(r.pvalue)
            );
            println!(
                "  method         {} ({} distribution)",
                r.used.kind(),
                r.used.distribution()
            );
            println!("  n              {} ({} zero differences)", r.n, r.zeros);
            println!("  r+ / r-        {} / {}", r.r_plus, r.r_minus);
            println!("  z              {:.4}", r.z);
            println!("  effect size r  {:.4}", r.effect_size_r);
        }
    }
    Ok(())
}

fn run_sus(a: SusArgs) -> Result<()> {
    let s = torso_eval::sus::summarize(torso_eval::sus::load(&a.answers)?);
    match a.format {
        Format::Json => println!("{}", serde_json::to_string(&s)?),
        Format::Table => {
            println!("{:<28} {:>6}", "participant", "SUS");
            for r in &s.scores {
                let mut who = r.participant.clone();
                for extra in [&r.interface, &r.task].into_iter().flatten() {
                    who.push_str(&format!(" / {extra}"));
                }
                println!("{who:<28} {:>6.1}", r.score);
            }
            // Interfaces and tasks are summarised apart, under a heading of their own.
            if let Some(g) = s.groups.first().filter(|g| g.label() != "all") {
                let heading = match (&g.interface, &g.task) {
                    (Some(_), Some(_)) => "interface / task",
                    (Some(_), None) => "interface",
                    _ => "task",
                };
                println!("{heading:<28} {:>6}", "SUS");
            }
            for g in &s.groups {
                match g.sd {
                    Some(sd) => println!(
                        "{:<28} {:>6.2} ± {sd:.2} (mean ± SD, n = {})",
                        g.label(),
                        g.mean,
                        g.n
                    ),
                    None => println!("{:<28} {:>6.2} (one questionnaire)", g.label(), g.mean),
                }
            }
        }
    }
    Ok(())
}

fn run_preference(a: PreferenceArgs) -> Result<()> {
    let p = torso_eval::preference::load(&a.answers)?;
    match a.format {
        Format::Json => println!("{}", json!({ "tasks": p })),
        Format::Table => {
            for t in &p {
                if !t.task.is_empty() {
                    println!("task {}", t.task);
                }
                println!(
                    "{:<9} {:>10} {:>10} {:>5}   ({} participants; higher score gets 1, tie gives both 1)",
                    "question", t.interfaces[0], t.interfaces[1], "ties", t.participants
                );
                for q in &t.questions {
                    println!(
                        "{:<9} {:>10} {:>10} {:>5}",
                        q.question, q.counts[0].count, q.counts[1].count, q.ties
                    );
                }
            }
        }
    }
    Ok(())
}
