//! Log–log error plots (`plotters`) for `strata integrate` and `strata converge`: panels of
//! lines with dots, each with a grey 1/√N reference line, written to PNG or SVG by extension
//! through an atomic write (temporary file, `fsync`, rename: a failure leaves the old plot).
//!
//! plotters draws into memory (an RGB buffer, or an SVG string); the PNG is encoded by
//! OpenImageIO like every other image Strata writes ([`strata::image_io::write_srgb8`]), so
//! plotters' own image encoder (the `image` crate and its codecs) is not built.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{anyhow, bail, Context};
use plotters::prelude::*;

use strata::fsutil::write_atomic;

/// One curve: its legend and its (x, y) points (non-positive or non-finite points are left
/// out: they have no place on log axes).
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// One chart.
pub struct Panel {
    pub title: String,
    pub x_desc: String,
    pub y_desc: String,
    pub series: Vec<Series>,
}

impl Panel {
    fn points(&self) -> impl Iterator<Item = (f64, f64)> + Clone + '_ {
        self.series.iter().flat_map(|s| s.points.iter().copied()).filter(|&(x, y)| usable(x) && usable(y))
    }
}

fn usable(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// The plot file's format, from its extension.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Png,
    Svg,
}

fn format(path: &Path) -> anyhow::Result<Format> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        _ => bail!("{}: the plot file must end in .png or .svg", path.display()),
    }
}

/// Checks the plot file's extension (before any work).
pub fn check_path(path: &Path) -> anyhow::Result<()> {
    format(path).map(drop)
}

/// Draws `panels` on a grid `cols` wide, each `panel_size` pixels, to `path`.
pub fn write(path: &Path, panels: &[Panel], cols: usize, panel_size: (u32, u32)) -> anyhow::Result<()> {
    let format = format(path)?;
    ensure_font()?;
    let drawn: Vec<&Panel> = panels.iter().filter(|p| p.points().next().is_some()).collect();
    if drawn.is_empty() {
        bail!("{}: nothing to plot (every value is zero)", path.display());
    }
    let cols = cols.clamp(1, drawn.len());
    let rows = drawn.len().div_ceil(cols);
    let size = (panel_size.0 * cols as u32, panel_size.1 * rows as u32);
    let failed = || format!("{}: plotting failed", path.display());
    match format {
        Format::Png => {
            let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
            draw(BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(), &drawn, rows, cols)
                .with_context(failed)?;
            strata::image_io::write_srgb8(path, size.0, size.1, &rgb)?;
        }
        Format::Svg => {
            let mut svg = String::new();
            draw(SVGBackend::with_string(&mut svg, size).into_drawing_area(), &drawn, rows, cols)
                .with_context(failed)?;
            write_atomic(path, svg.as_bytes())
                .with_context(|| format!("{}: cannot write", path.display()))?;
        }
    }
    Ok(())
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    panels: &[&Panel],
    rows: usize,
    cols: usize,
) -> anyhow::Result<()> {
    let err = |e: &dyn std::fmt::Display| anyhow!("{e}");
    root.fill(&WHITE).map_err(|e| err(&e))?;
    for (panel, area) in panels.iter().zip(root.split_evenly((rows, cols)).iter()) {
        let pts = panel.points();
        let (x_lo, x_hi) =
            pts.clone().fold((f64::INFINITY, 0.0f64), |(lo, hi), (x, _)| (lo.min(x), hi.max(x)));
        let (y_lo, y_hi) =
            pts.clone().fold((f64::INFINITY, 0.0f64), |(lo, hi), (_, y)| (lo.min(y), hi.max(y)));
        let x_hi = x_hi.max(x_lo * 2.0);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d((x_lo / 1.3..x_hi * 1.3).log_scale(), (y_lo / 2.0..y_hi * 3.0).log_scale())
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(&panel.x_desc)
            .y_desc(&panel.y_desc)
            .x_label_formatter(&|x| format!("{}", x.round() as u64))
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(|e| err(&e))?;
        // The 1/√N line through the first point of the first series.
        if let Some((x0, y0)) = pts.clone().next() {
            let c = y0 * x0.sqrt();
            let grey = RGBColor(120, 120, 120);
            chart
                .draw_series(LineSeries::new([x_lo, x_hi].map(|n| (n, c / n.sqrt())), grey.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label("reference 1/√N (slope −0.5)")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(2)));
        }
        for (k, s) in panel.series.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let pts: Vec<(f64, f64)> =
                s.points.iter().copied().filter(|&(x, y)| usable(x) && usable(y)).collect();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(3)))
                .map_err(|e| err(&e))?
                .label(s.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3)));
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled()))).map_err(|e| err(&e))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 17))
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Fonts tried in order when `STRATA_FONT` is not set.
const FONT_CANDIDATES: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
];

/// Registers a TrueType font as plotters' "sans-serif" once (plotters' `ab_glyph` backend
/// needs the font bytes for the life of the process, so they are leaked once).
fn ensure_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    let result = REGISTERED.get_or_init(|| {
        let env = std::env::var_os("STRATA_FONT").map(PathBuf::from);
        let candidates: Vec<PathBuf> =
            env.into_iter().chain(FONT_CANDIDATES.iter().map(PathBuf::from)).collect();
        let path = candidates.iter().find(|p| p.is_file()).ok_or_else(|| {
            format!(
                "no TrueType font found for the plot (tried {}); set STRATA_FONT=/path/to/font.ttf \
                 or install fonts-dejavu-core",
                candidates.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
            )
        })?;
        let bytes = strata::fsutil::read_input(path, 64 << 20)
            .map_err(|e| format!("reading font {}: {e}", path.display()))?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, bytes)
            .map_err(|_| format!("{} is not a usable TrueType/OpenType font", path.display()))?;
        Ok(path.clone())
    });
    result.as_ref().map(|_| ()).map_err(|e| anyhow!("{e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panel() -> Panel {
        Panel {
            title: "test".into(),
            x_desc: "N".into(),
            y_desc: "error".into(),
            series: vec![Series { label: "a".into(), points: vec![(1.0, 1.0), (4.0, 0.5), (16.0, 0.0)] }],
        }
    }

    #[test]
    fn writes_png_and_svg_and_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["p.png", "p.svg"] {
            write(&dir.path().join(name), &[panel(), panel(), panel()], 2, (300, 200)).unwrap();
        }
        let png = std::fs::read(dir.path().join("p.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert!(std::fs::read_to_string(dir.path().join("p.svg")).unwrap().contains("<svg"));
        assert!(write(&dir.path().join("p.gif"), &[panel()], 1, (300, 200)).is_err());
        let empty = Panel { series: vec![], ..panel() };
        assert!(write(&dir.path().join("q.png"), &[empty], 1, (300, 200)).is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2, "only the two plots");
    }
}
