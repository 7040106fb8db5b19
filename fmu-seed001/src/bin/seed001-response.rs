//! `seed001-response OUT_DIR [--freq LIST] [--set NAME=LIST]... [--zip]`
//!
//! The analytic frequency response of seed 001's model (its eq. 18-21) for
//! the product (or, with `--zip`, the element-wise pairing) of parameter
//! values, written as `OUT_DIR/freqresp.csv` and `OUT_DIR/afr_unity.csv` in
//! the columns of `master freqresp`, so both overlay in one plot.
//!
//! LIST: `START:STOP:STEP` (inclusive) or `V1,V2,...`. NAME: a parameter of
//! the model (`f`, `m1`, `a2`, `l2`, ...), optionally prefixed by the
//! element name as a layout writes it (`paper.f`).

#![forbid(unsafe_code)]

use clap::Parser;
use fmu_seed001::params::PaperParams;
use fmu_seed001::response::{Curve, write_csv};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(about = "Analytic AFR/PFR of seed 001's linear model, in master freqresp's CSV columns")]
struct Args {
    /// Folder for freqresp.csv and afr_unity.csv.
    out: PathBuf,
    /// Angular frequencies, rad/s.
    #[arg(long, default_value = "0.05:1.2:0.05")]
    freq: String,
    /// NAME=LIST: one curve per value (several --set: their product).
    #[arg(long = "set")]
    sets: Vec<String>,
    /// Pair the values of the --set axes element-wise instead of their product.
    #[arg(long)]
    zip: bool,
    /// Apply the steering force at the front axle (the parameter `steer_at_axle`).
    #[arg(long)]
    steer_at_axle: bool,
}

/// `START:STOP:STEP` or `V1,V2,...` as written values (text kept for the CSV).
fn values(list: &str) -> Result<Vec<String>, String> {
    let parts: Vec<&str> = list.split(':').collect();
    if parts.len() == 3 {
        let num = |s: &str| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{s}' in '{list}' is not a number"))
        };
        let (a, b, h) = (num(parts[0])?, num(parts[1])?, num(parts[2])?);
        if !(h > 0.0 && b >= a) {
            return Err(format!("'{list}': need START <= STOP and STEP > 0"));
        }
        let n = ((b - a) / h + 1e-9).floor() as usize;
        // decimals of the step, so 0.1 + 2*0.02 prints as 0.14
        let decimals = parts[2].split('.').nth(1).map_or(0, str::len);
        return Ok((0..=n)
            .map(|i| format!("{:.*}", decimals, a + h * i as f64))
            .collect());
    }
    Ok(list.split(',').map(|s| s.trim().to_string()).collect())
}

fn run(args: Args) -> Result<(), String> {
    let omegas: Vec<f64> = values(&args.freq)?
        .iter()
        .map(|v| {
            v.parse::<f64>()
                .ok()
                .filter(|w| *w > 0.0)
                .ok_or_else(|| format!("--freq: '{v}' is not a positive frequency"))
        })
        .collect::<Result<_, _>>()?;
    let mut axes: Vec<(String, String, Vec<String>)> = Vec::new();
    for s in &args.sets {
        let (name, list) = s
            .split_once('=')
            .ok_or_else(|| format!("--set {s}: expected NAME=LIST"))?;
        let param = name.strip_prefix("paper.").unwrap_or(name).to_string();
        if PaperParams::default().get(&param).is_none() {
            return Err(format!("--set {s}: the model has no parameter '{param}'"));
        }
        if axes.iter().any(|(_, p, _)| *p == param) {
            return Err(format!("--set {s}: '{param}' is set twice"));
        }
        axes.push((name.to_string(), param, values(list)?));
    }
    let base = PaperParams {
        steer_at_axle: args.steer_at_axle,
        ..PaperParams::default()
    };
    // the cases: product (last axis fastest) or zip
    let mut cases: Vec<Vec<usize>> = vec![vec![]];
    if args.zip {
        let n = axes.first().map_or(0, |a| a.2.len());
        if axes.iter().any(|a| a.2.len() != n) {
            return Err("--zip: every --set needs the same number of values".into());
        }
        cases = (0..n).map(|i| vec![i; axes.len()]).collect();
    } else {
        for (_, _, vals) in &axes {
            cases = cases
                .into_iter()
                .flat_map(|c| {
                    (0..vals.len()).map(move |i| {
                        let mut c = c.clone();
                        c.push(i);
                        c
                    })
                })
                .collect();
        }
    }
    let mut curves = Vec::new();
    for case in cases {
        let mut params = base;
        let mut sets = Vec::new();
        for ((name, param, vals), &i) in axes.iter().zip(&case) {
            let v: f64 = vals[i]
                .parse()
                .map_err(|_| format!("--set {name}: '{}' is not a number", vals[i]))?;
            params.set(param, v);
            sets.push((name.clone(), vals[i].clone()));
        }
        params
            .validate()
            .map_err(|e| format!("case {sets:?}: {e}"))?;
        curves.push(Curve { sets, params });
    }
    write_csv(&args.out, &curves, &omegas).map_err(|e| e.to_string())?;
    eprintln!(
        "wrote {} and {} ({} curves x {} frequencies)",
        args.out.join("freqresp.csv").display(),
        args.out.join("afr_unity.csv").display(),
        curves.len(),
        omegas.len()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("seed001-response: {e}");
            ExitCode::FAILURE
        }
    }
}
