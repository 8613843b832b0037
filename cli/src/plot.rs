//! SVG and PNG plots (plotters). PNG text is drawn with the bundled DejaVu Sans
//! (assets/DejaVuSans.ttf, Bitstream Vera licence in assets/), registered once.

use crate::report::{mph, significant};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const SIZE: (u32, u32) = (1024, 720);
const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

type PlotResult = Result<(), String>;

fn register_font() -> PlotResult {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            result = Err("the bundled font could not be registered".to_string());
        }
    });
    result
}

/// A named series of y values over the shared x values (NaN: no point there).
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Values, one per x.
    pub y: Vec<f64>,
}

impl Series {
    /// A series.
    pub fn new(name: impl Into<String>, y: Vec<f64>) -> Series {
        Series { name: name.into(), y }
    }
}

/// Tick labels an engineer reads: `0.002`, `1e-4`, `250`, `1e6`, never `9.999999999999999e-5`.
fn tick(v: &f64) -> String {
    significant(*v, 4)
}

/// [`tick`] on an axis spanning `span`: a tick within 1e-9 of the span of zero is 0
/// (plotters' tick values accumulate rounding: the zero tick read `1.735e-18`).
fn tick_on(span: f64) -> impl Fn(&f64) -> String {
    move |v: &f64| tick(&snap(*v, span))
}

/// `v`, or 0 when it is zero to rounding on an axis spanning `span`.
fn snap(v: f64, span: f64) -> f64 {
    if v.abs() <= 1e-9 * span.abs() { 0.0 } else { v }
}

/// A line chart: title, axis labels, log axes.
#[derive(Debug, Clone)]
pub struct Chart<'a> {
    /// Title.
    pub title: &'a str,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
}

fn range(v: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite() && (!log || *x > 0.0)) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return if log { (1e-6, 1.0) } else { (0.0, 1.0) };
    }
    if hi <= lo {
        return if log { (lo / 2.0, lo * 2.0) } else { (lo - 1.0, hi + 1.0) };
    }
    if log {
        (lo, hi)
    } else {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    }
}

/// The legend in the upper right corner, over a translucent box (plotters' default puts
/// it in the middle of the data).
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    ctx: &mut ChartContext<'a, DB, CT>,
    at: LegendAt,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let position = match at {
        LegendAt::UpperRight => SeriesLabelPosition::UpperRight,
        LegendAt::LowerRight => SeriesLabelPosition::LowerRight,
        LegendAt::UpperLeft => SeriesLabelPosition::UpperLeft,
    };
    ctx.configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
}

/// Where a chart's legend sits.
#[derive(Debug, Clone, Copy, Default)]
enum LegendAt {
    #[default]
    UpperRight,
    LowerRight,
    /// Clear of a bifurcation diagram's small-amplitude end (its linear critical speed).
    UpperLeft,
}

/// How a line chart draws: point marks, and x ticks as speeds in m/s with mph.
#[derive(Debug, Clone, Copy, Default)]
struct Style {
    marks: bool,
    mph: bool,
    /// Where the legend sits (lower right for a study: its stable sets run along the top).
    legend: LegendAt,
}

/// `10 (22 mph)`: a speed tick in m/s with its value in mph.
fn mph_tick(v: &f64) -> String {
    format!("{} ({:.0} mph)", tick(v), mph(*v))
}

/// [`mph_tick`] on an axis spanning `span`, zero snapped as in [`tick_on`].
fn mph_tick_on(span: f64) -> impl Fn(&f64) -> String {
    move |v: &f64| mph_tick(&snap(*v, span))
}

/// A shaded x range with a legend entry (an unstable speed band); shades of the same
/// name share one colour and one legend entry.
#[derive(Debug, Clone)]
pub struct Shade {
    /// Legend entry.
    pub name: String,
    /// From x.
    pub from: f64,
    /// To x.
    pub to: f64,
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart,
    x: &[f64],
    series: &[Series],
    style: Style,
    shades: &[Shade],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1) = range(x.iter().copied(), chart.log_x);
    let (y0, y1) = range(series.iter().flat_map(|s| s.y.iter().copied()), chart.log_y);
    let mut builder = ChartBuilder::on(root);
    builder.caption(chart.title, ("sans-serif", 24)).margin(16).x_label_area_size(48).y_label_area_size(84);
    macro_rules! plot {
        ($ctx:expr) => {{
            let mut ctx = $ctx.map_err(e)?;
            ctx.configure_mesh()
                .x_desc(chart.x_label)
                .y_desc(chart.y_label)
                .x_label_formatter(&|v: &f64| if style.mph { mph_tick_on(x1 - x0)(v) } else { tick_on(x1 - x0)(v) })
                .y_label_formatter(&tick_on(y1 - y0))
                .label_style(("sans-serif", 15))
                .draw()
                .map_err(e)?;
            let mut names: Vec<&str> = Vec::new();
            for sh in shades {
                if !names.contains(&sh.name.as_str()) {
                    names.push(&sh.name);
                }
            }
            for (k, name) in names.iter().enumerate() {
                let color = COLORS[(k + 1) % COLORS.len()].mix(0.18);
                let rects =
                    shades.iter().filter(|sh| sh.name == *name).map(|sh| Rectangle::new([(sh.from, y0), (sh.to, y1)], color.filled()));
                ctx.draw_series(rects)
                    .map_err(e)?
                    .label(name.to_string())
                    .legend(move |(px, py)| Rectangle::new([(px, py - 6), (px + 20, py + 6)], color.filled()));
            }
            if !shades.is_empty() && y0 < 0.0 && y1 > 0.0 {
                ctx.draw_series(LineSeries::new([(x0, 0.0), (x1, 0.0)], BLACK.stroke_width(1))).map_err(e)?;
            }
            for (k, s) in series.iter().enumerate() {
                let color = COLORS[k % COLORS.len()];
                let points: Vec<(f64, f64)> = x
                    .iter()
                    .copied()
                    .zip(s.y.iter().copied())
                    .filter(|(a, b)| a.is_finite() && b.is_finite() && (!chart.log_x || *a > 0.0) && (!chart.log_y || *b > 0.0))
                    .collect();
                if style.marks {
                    ctx.draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled()))).map_err(e)?;
                }
                ctx.draw_series(LineSeries::new(points, color.stroke_width(2)))
                    .map_err(e)?
                    .label(s.name.clone())
                    .legend(move |(px, py)| PathElement::new(vec![(px, py), (px + 20, py)], color.stroke_width(2)));
            }
            legend(&mut ctx, style.legend).map_err(e)?;
        }};
    }
    match (chart.log_x, chart.log_y) {
        (true, true) => plot!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())),
        (true, false) => plot!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)),
        (false, true) => plot!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())),
        (false, false) => plot!(builder.build_cartesian_2d(x0..x1, y0..y1)),
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Line chart as `<prefix>.svg` and `<prefix>.png`; returns both paths.
pub fn lines(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series]) -> Result<Drawn, String> {
    line_chart(prefix, chart, x, series, Style::default())
}

/// Line chart with every point marked (few points, e.g. a study).
pub fn points(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series]) -> Result<Drawn, String> {
    line_chart(prefix, chart, x, series, Style { marks: true, mph: false, legend: LegendAt::LowerRight })
}

/// A bifurcation diagram: points marked and joined, x in m/s with mph, the legend upper
/// left (clear of the small-amplitude end at the right).
pub fn diagram(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series]) -> Result<Drawn, String> {
    line_chart(prefix, chart, x, series, Style { marks: true, mph: true, legend: LegendAt::UpperLeft })
}

/// Line chart over speeds in m/s, each tick with its mph.
pub fn speed_lines(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series]) -> Result<Drawn, String> {
    line_chart(prefix, chart, x, series, Style { marks: false, mph: true, legend: LegendAt::UpperRight })
}

/// Line chart over speeds with shaded speed ranges (unstable bands) and y = 0 drawn.
pub fn speed_bands(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series], shades: &[Shade]) -> Result<Drawn, String> {
    register_font()?;
    let style = Style { marks: false, mph: true, legend: LegendAt::UpperRight };
    draw_pair(
        prefix,
        |svg| draw(&SVGBackend::with_string(svg, SIZE).into_drawing_area(), chart, x, series, style, shades),
        |png| draw(&BitMapBackend::with_buffer(png, SIZE).into_drawing_area(), chart, x, series, style, shades),
    )
}

fn line_chart(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series], style: Style) -> Result<Drawn, String> {
    register_font()?;
    draw_pair(
        prefix,
        |svg| draw(&SVGBackend::with_string(svg, SIZE).into_drawing_area(), chart, x, series, style, &[]),
        |png| draw(&BitMapBackend::with_buffer(png, SIZE).into_drawing_area(), chart, x, series, style, &[]),
    )
}

/// A chart drawn in memory: `<prefix>.svg` and `<prefix>.png` with their bytes, each
/// carrying the mark by which a later run knows the file is its own ([`write`] writes).
pub type Drawn = [(PathBuf, Vec<u8>); 2];

/// How a plot's SVG starts (a comment before the root element is valid XML).
const SVG_MARK: &str = "<!-- @generated by eom: a plot; --plot replaces it -->";

/// The PNG tEXt entry of a plot: keyword and text.
const PNG_MARK: (&str, &str) = ("Software", "eom plot");

/// Draws one chart as SVG text and as an RGB bitmap, both in memory, and pairs them with
/// `<prefix>.svg` and `<prefix>.png` (the extension appended, so `run.v2` gives
/// `run.v2.svg`). Nothing touches the disk here: [`write`] writes all of a command's
/// charts at once.
fn draw_pair(
    prefix: &Path,
    svg: impl FnOnce(&mut String) -> PlotResult,
    png: impl FnOnce(&mut [u8]) -> PlotResult,
) -> Result<Drawn, String> {
    let with = |ext: &str| PathBuf::from(format!("{}.{ext}", prefix.display()));
    let (svg_path, png_path) = (with("svg"), with("png"));
    let mut text = String::new();
    svg(&mut text).map_err(|e| format!("{}: {e}", svg_path.display()))?;
    let mut rgb = vec![0u8; SIZE.0 as usize * SIZE.1 as usize * 3];
    png(&mut rgb).map_err(|e| format!("{}: {e}", png_path.display()))?;
    let encoded = encode_png(&rgb).map_err(|e| format!("{}: {e}", png_path.display()))?;
    Ok([(svg_path, format!("{SVG_MARK}\n{text}").into_bytes()), (png_path, encoded)])
}

/// An RGB bitmap of [`SIZE`] as PNG bytes, with the [`PNG_MARK`] text chunk.
fn encode_png(rgb: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, SIZE.0, SIZE.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.add_text_chunk(PNG_MARK.0.to_string(), PNG_MARK.1.to_string()).map_err(|e| e.to_string())?;
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

/// Is the file at `path` a plot this tool wrote (an SVG that starts with [`SVG_MARK`], a
/// PNG with the [`PNG_MARK`] text before its image data)? Reads at most 64 KiB.
fn is_our_plot(path: &Path) -> bool {
    use std::io::Read as _;
    let mut head = Vec::new();
    let read = std::fs::File::open(path).and_then(|f| f.take(64 << 10).read_to_end(&mut head));
    read.is_ok() && (head.starts_with(SVG_MARK.as_bytes()) || png_has_mark(&head))
}

/// Does a PNG's start hold the tEXt chunk `PNG_MARK` before its first IDAT?
fn png_has_mark(bytes: &[u8]) -> bool {
    let want: Vec<u8> = [PNG_MARK.0.as_bytes(), &[0], PNG_MARK.1.as_bytes()].concat();
    let Some(mut rest) = bytes.strip_prefix(b"\x89PNG\r\n\x1a\n".as_slice()) else { return false };
    while rest.len() >= 12 {
        let len = u32::from_be_bytes([rest[0], rest[1], rest[2], rest[3]]) as usize;
        let (kind, body) = (&rest[4..8], &rest[8..]);
        if kind == b"IDAT" || body.len() < len + 4 {
            return false;
        }
        if kind == b"tEXt" && body[..len] == want[..] {
            return true;
        }
        rest = &body[len + 4..];
    }
    false
}

/// Writes every drawn chart, all files or none (export's rule: temporaries renamed into
/// place, a failed rename restoring what it replaced), never over a file that is not a
/// plot this tool wrote nor over one output twice. A directory created for them is
/// removed again when writing fails. Returns the pairs written.
pub fn write(drawn: Vec<Drawn>) -> Result<Vec<[PathBuf; 2]>, String> {
    let files: Vec<(PathBuf, Vec<u8>)> = drawn.iter().flatten().cloned().collect();
    for (k, (path, _)) in files.iter().enumerate() {
        if files[..k].iter().any(|(p, _)| export::files::same_file(p, path)) {
            return Err(export::files::WriteError::SameFile(path.clone()).to_string());
        }
        if path.exists() && !is_our_plot(path) {
            return Err(format!(
                "{} exists and is not a plot written by eom; refusing to replace it (choose another --plot, or remove it yourself)",
                path.display()
            ));
        }
    }
    let missing: Vec<PathBuf> =
        files.iter().filter_map(|(p, _)| p.parent().filter(|d| !d.as_os_str().is_empty() && !d.exists()).map(Path::to_path_buf)).collect();
    export::files::write_bytes_all_or_nothing(&files).map_err(|e| {
        for d in &missing {
            let _ = std::fs::remove_dir(d);
        }
        e.to_string()
    })?;
    Ok(drawn.into_iter().map(|[(a, _), (b, _)]| [a, b]).collect())
}

/// A Bode plot: magnitude (upper panel, log) and phase in degrees (lower panel), log frequency.
pub fn bode(prefix: &Path, title: &str, unit: &str, f: &[f64], mag: &[Series], phase: &[Series]) -> Result<Drawn, String> {
    register_font()?;
    fn both<DB: DrawingBackend>(
        root: DrawingArea<DB, Shift>,
        title: &str,
        unit: &str,
        f: &[f64],
        mag: &[Series],
        phase: &[Series],
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let (top, bottom) = root.split_vertically(SIZE.1 * 3 / 5);
        draw(
            &top,
            &Chart { title, x_label: "frequency (Hz)", y_label: &format!("|H| ({unit})"), log_x: true, log_y: true },
            f,
            mag,
            Style::default(),
            &[],
        )?;
        let chart = Chart { title: "phase (unwrapped)", x_label: "frequency (Hz)", y_label: "phase (deg)", log_x: true, log_y: false };
        draw(&bottom, &chart, f, phase, Style::default(), &[])?;
        root.present().map_err(|e| e.to_string())
    }
    draw_pair(
        prefix,
        |svg| both(SVGBackend::with_string(svg, SIZE).into_drawing_area(), title, unit, f, mag, phase),
        |png| both(BitMapBackend::with_buffer(png, SIZE).into_drawing_area(), title, unit, f, mag, phase),
    )
}

/// A root locus: `(x, y)` point groups, one colour and legend entry per group, the
/// stability boundary x = 0 drawn, and `marks` (e.g. the critical root) as labelled crosses.
pub fn root_locus(
    prefix: &Path,
    chart: &Chart,
    groups: &[(String, Vec<(f64, f64)>)],
    marks: &[(String, (f64, f64))],
) -> Result<Drawn, String> {
    register_font()?;
    fn one<DB: DrawingBackend>(
        root: DrawingArea<DB, Shift>,
        chart: &Chart,
        groups: &[(String, Vec<(f64, f64)>)],
        marks: &[(String, (f64, f64))],
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let xs = groups.iter().flat_map(|g| g.1.iter().map(|p| p.0)).chain(marks.iter().map(|m| m.1.0)).chain([0.0]);
        let (x0, x1) = range(xs, false);
        let (y0, y1) = range(groups.iter().flat_map(|g| g.1.iter().map(|p| p.1)).chain([0.0]), false);
        let mut ctx = ChartBuilder::on(&root)
            .caption(chart.title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(84)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        ctx.configure_mesh()
            .x_desc(chart.x_label)
            .y_desc(chart.y_label)
            .x_label_formatter(&tick_on(x1 - x0))
            .y_label_formatter(&tick_on(y1 - y0))
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(e)?;
        ctx.draw_series(LineSeries::new([(0.0, y0), (0.0, y1)], BLACK.stroke_width(3)))
            .map_err(e)?
            .label("Re λ = 0 (stability boundary)")
            .legend(|(px, py)| PathElement::new(vec![(px, py), (px + 20, py)], BLACK.stroke_width(3)));
        for (k, (name, pts)) in groups.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            ctx.draw_series(pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|&p| Circle::new(p, 2, color.filled())))
                .map_err(e)?
                .label(name.clone())
                .legend(move |(px, py)| Circle::new((px + 10, py), 4, color.filled()));
        }
        for (name, p) in marks {
            ctx.draw_series([Cross::new(*p, 10, RED.stroke_width(3))])
                .map_err(e)?
                .label(name.clone())
                .legend(|(px, py)| Cross::new((px + 10, py), 6, RED.stroke_width(3)));
        }
        legend(&mut ctx, LegendAt::UpperRight).map_err(e)?;
        root.present().map_err(e)
    }
    draw_pair(
        prefix,
        |svg| one(SVGBackend::with_string(svg, SIZE).into_drawing_area(), chart, groups, marks),
        |png| one(BitMapBackend::with_buffer(png, SIZE).into_drawing_area(), chart, groups, marks),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tick_at_zero_to_rounding_reads_0() {
        assert_eq!(tick_on(4.0)(&1.735e-18), "0");
        assert_eq!(tick_on(4.0)(&-2.2e-17), "0");
        assert_eq!(tick_on(4.0)(&0.5), "0.5");
        assert_eq!(tick_on(1e-12)(&1e-18), "1e-18");
        assert_eq!(mph_tick_on(60.0)(&3e-16), "0 (0 mph)");
    }

    #[test]
    fn a_png_is_ours_by_its_text_chunk_only() {
        let ours = encode_png(&vec![255u8; SIZE.0 as usize * SIZE.1 as usize * 3]).unwrap();
        assert!(png_has_mark(&ours));
        // The same image without the chunk, and truncated or foreign bytes, are not.
        let mut plain = Vec::new();
        let mut enc = png::Encoder::new(&mut plain, 2, 2);
        enc.set_color(png::ColorType::Rgb);
        enc.write_header().unwrap().write_image_data(&[0u8; 12]).unwrap();
        assert!(!png_has_mark(&plain));
        assert!(!png_has_mark(&ours[..20]));
        assert!(!png_has_mark(b"my picture"));
    }
}
