//! The values seed 001 quotes in its text (studies/seed001/paper-values.csv).

use std::path::Path;

/// One quoted value.
#[derive(Debug, Clone)]
pub struct Quote {
    pub figure: u32,
    /// The parameter value it belongs to (none for a range over values).
    pub value: Option<f64>,
    pub omega: Option<f64>,
    /// `AFR`, `PFR_deg`, `w0`, `w0_min`, `w0_max`.
    pub quantity: String,
    pub paper: f64,
    /// How a contradictory passage is read: `graphs`, `text` or empty.
    pub reading: String,
}

pub fn read(path: &Path) -> Result<Vec<Quote>, String> {
    let mut rdr = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        let opt = |i: usize| rec[i].parse::<f64>().ok();
        out.push(Quote {
            figure: rec[0]
                .parse()
                .map_err(|_| format!("{}: figure '{}'", path.display(), &rec[0]))?,
            value: opt(2),
            omega: opt(3),
            quantity: rec[4].to_string(),
            paper: opt(5).ok_or_else(|| format!("{}: value '{}'", path.display(), &rec[5]))?,
            reading: rec[6].to_string(),
        });
    }
    Ok(out)
}

/// The quoted value for figure `fig`, parameter value `v` (or none), at
/// `omega` (or none), of `quantity` and `reading`.
pub fn find<'a>(
    quotes: &'a [Quote],
    fig: u32,
    v: Option<f64>,
    omega: Option<f64>,
    quantity: &str,
    reading: &str,
) -> Option<&'a Quote> {
    let same = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => (a - b).abs() < 1e-9,
        _ => false,
    };
    quotes.iter().find(|q| {
        q.figure == fig
            && same(q.value, v)
            && same(q.omega, omega)
            && q.quantity == quantity
            && q.reading == reading
    })
}
