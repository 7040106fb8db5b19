//! What every plot of the master shares: the image formats, the font, the
//! chart frame, labelled lines and the legend, and rendering a drawing to a
//! file as SVG or PNG.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// Image format of the plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotFormat {
    Svg,
    Png,
}

impl PlotFormat {
    /// The file name extension.
    pub fn extension(self) -> &'static str {
        match self {
            PlotFormat::Svg => "svg",
            PlotFormat::Png => "png",
        }
    }
}

/// A failure of a drawing backend (plotters' errors are generic over the
/// backend; this keeps the cause as it is).
pub type DrawError = Box<dyn std::error::Error + Send + Sync>;

/// A plot that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error(
        "plots need a TrueType font for their labels: set MASTER_PLOT_FONT=/path/to/font.ttf \
         (on Debian: apt-get install fonts-dejavu-core)"
    )]
    NoFont,
    #[error(transparent)]
    Io(#[from] super::FileError),
    #[error("{}: {source}", .path.display())]
    Draw {
        path: PathBuf,
        #[source]
        source: DrawError,
    },
}

/// Something drawn on a drawing area of any backend.
pub trait Drawing {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), DrawError>
    where
        DB::ErrorType: 'static;
}

/// Draw `drawing` into `path`, `size` pixels, as `format`.
pub fn render(
    drawing: &impl Drawing,
    path: &Path,
    format: PlotFormat,
    size: (u32, u32),
) -> Result<(), PlotError> {
    ensure_font()?;
    match format {
        PlotFormat::Svg => drawing.draw(SVGBackend::new(path, size).into_drawing_area()),
        PlotFormat::Png => drawing.draw(BitMapBackend::new(path, size).into_drawing_area()),
    }
    .map_err(|source| PlotError::Draw {
        path: path.to_path_buf(),
        source,
    })
}

/// The chart type of every plot: f64 against f64.
pub type XyChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart on `area` in the frame every plot shares: a sans-serif caption
/// of `caption_size`, the same margin and label areas, and the mesh with
/// the axis titles `x_desc`, `y_desc` drawn.
pub fn framed_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    caption_size: u32,
    (x, y): (Range<f64>, Range<f64>),
    (x_desc, y_desc): (&str, &str),
) -> Result<XyChart<'a, DB>, DrawError>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", caption_size))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()?;
    Ok(chart)
}

/// Series `i` as a line (its finite points) in the palette's i-th colour,
/// with `name` in the legend; returns the colour.
pub fn labelled_line<'a, DB: DrawingBackend + 'a>(
    chart: &mut XyChart<'a, DB>,
    i: usize,
    name: &str,
    pts: &[(f64, f64)],
) -> Result<RGBAColor, DrawError>
where
    DB::ErrorType: 'static,
{
    let color = Palette99::pick(i).to_rgba();
    chart
        .draw_series(LineSeries::new(
            pts.iter()
                .copied()
                .filter(|(a, b)| a.is_finite() && b.is_finite()),
            color.stroke_width(2),
        ))?
        .label(name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    Ok(color)
}

/// The legend of the labelled series, boxed, at `position`.
pub fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut XyChart<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()?;
    Ok(())
}

/// Register a TrueType font as plotters' "sans-serif", once per process:
/// `$MASTER_PLOT_FONT`, then common system fonts. [`render`] does it; a
/// drawing made otherwise calls it first.
pub fn ensure_font() -> Result<(), PlotError> {
    static FONT: OnceLock<bool> = OnceLock::new();
    let found = *FONT.get_or_init(|| {
        let mut candidates: Vec<PathBuf> = Vec::new();
        if let Some(p) = std::env::var_os("MASTER_PLOT_FONT") {
            candidates.push(PathBuf::from(p));
        }
        for p in [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
            "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
            "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
            "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
            "/Library/Fonts/Arial.ttf",
            "C:\\Windows\\Fonts\\arial.ttf",
        ] {
            candidates.push(PathBuf::from(p));
        }
        candidates.iter().any(|p| {
            std::fs::read(p).is_ok_and(|bytes| {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
            })
        })
    });
    if found {
        Ok(())
    } else {
        Err(PlotError::NoFont)
    }
}
