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
    low: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    ctx.configure_series_labels()
        .position(if low { SeriesLabelPosition::LowerRight } else { SeriesLabelPosition::UpperRight })
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
}

/// How a line chart draws: point marks, and x ticks as speeds in m/s with mph.
#[derive(Debug, Clone, Copy, Default)]
struct Style {
    marks: bool,
    mph: bool,
    /// Legend in the lower right (a study's stable sets run along the top).
    legend_low: bool,
}

/// `10 (22 mph)`: a speed tick in m/s with its value in mph.
fn mph_tick(v: &f64) -> String {
    format!("{} ({:.0} mph)", tick(v), mph(*v))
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
                .x_label_formatter(if style.mph { &mph_tick } else { &tick })
                .y_label_formatter(&tick)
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
            legend(&mut ctx, style.legend_low).map_err(e)?;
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
pub fn lines(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series]) -> Result<[PathBuf; 2], String> {
    line_chart(prefix, chart, x, series, Style::default())
}

/// Line chart with every point marked (few points, e.g. a study).
pub fn points(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series]) -> Result<[PathBuf; 2], String> {
    line_chart(prefix, chart, x, series, Style { marks: true, mph: false, legend_low: true })
}

/// Line chart over speeds in m/s, each tick with its mph.
pub fn speed_lines(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series]) -> Result<[PathBuf; 2], String> {
    line_chart(prefix, chart, x, series, Style { marks: false, mph: true, legend_low: false })
}

/// Line chart over speeds with shaded speed ranges (unstable bands) and y = 0 drawn.
pub fn speed_bands(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series], shades: &[Shade]) -> Result<[PathBuf; 2], String> {
    register_font()?;
    let style = Style { marks: false, mph: true, legend_low: false };
    write_pair(
        prefix,
        |svg| draw(&SVGBackend::new(svg, SIZE).into_drawing_area(), chart, x, series, style, shades),
        |png| draw(&BitMapBackend::new(png, SIZE).into_drawing_area(), chart, x, series, style, shades),
    )
}

fn line_chart(prefix: &Path, chart: &Chart, x: &[f64], series: &[Series], style: Style) -> Result<[PathBuf; 2], String> {
    register_font()?;
    write_pair(
        prefix,
        |svg| draw(&SVGBackend::new(svg, SIZE).into_drawing_area(), chart, x, series, style, &[]),
        |png| draw(&BitMapBackend::new(png, SIZE).into_drawing_area(), chart, x, series, style, &[]),
    )
}

/// `<prefix>.svg` and `<prefix>.png` (the extension appended, so `run.v2` gives
/// `run.v2.svg`), both written or neither: each is drawn into a temporary file beside
/// it and the two are renamed into place only when both are drawn. A directory created
/// for them is removed again when drawing fails.
fn write_pair(
    prefix: &Path,
    svg: impl FnOnce(&Path) -> Result<(), String>,
    png: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<[PathBuf; 2], String> {
    let with = |ext: &str| PathBuf::from(format!("{}.{ext}", prefix.display()));
    let (svg_path, png_path) = (with("svg"), with("png"));
    let dir = svg_path.parent().filter(|d| !d.as_os_str().is_empty()).map(Path::to_path_buf);
    let created = match &dir {
        Some(d) if !d.exists() => {
            std::fs::create_dir_all(d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
            true
        }
        _ => false,
    };
    // The temporary names keep the extension: the bitmap encoder picks its format from it.
    let temp = |p: &Path, ext: &str| {
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        p.with_file_name(format!(".{name}.{}.tmp.{ext}", std::process::id()))
    };
    let (svg_tmp, png_tmp) = (temp(&svg_path, "svg"), temp(&png_path, "png"));
    let drawn = svg(&svg_tmp)
        .map_err(|e| format!("{}: {e}", svg_path.display()))
        .and_then(|()| png(&png_tmp).map_err(|e| format!("{}: {e}", png_path.display())))
        .and_then(|()| std::fs::rename(&svg_tmp, &svg_path).map_err(|e| format!("{}: {e}", svg_path.display())))
        .and_then(|()| std::fs::rename(&png_tmp, &png_path).map_err(|e| format!("{}: {e}", png_path.display())));
    if let Err(e) = drawn {
        for p in [&svg_tmp, &png_tmp] {
            let _ = std::fs::remove_file(p);
        }
        if created && let Some(d) = &dir {
            let _ = std::fs::remove_dir(d);
        }
        return Err(e);
    }
    Ok([svg_path, png_path])
}

/// A Bode plot: magnitude (upper panel, log) and phase in degrees (lower panel), log frequency.
pub fn bode(prefix: &Path, title: &str, unit: &str, f: &[f64], mag: &[Series], phase: &[Series]) -> Result<[PathBuf; 2], String> {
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
    write_pair(
        prefix,
        |svg| both(SVGBackend::new(svg, SIZE).into_drawing_area(), title, unit, f, mag, phase),
        |png| both(BitMapBackend::new(png, SIZE).into_drawing_area(), title, unit, f, mag, phase),
    )
}

/// A root locus: `(x, y)` point groups, one colour and legend entry per group, the
/// stability boundary x = 0 drawn, and `marks` (e.g. the critical root) as labelled crosses.
pub fn root_locus(
    prefix: &Path,
    chart: &Chart,
    groups: &[(String, Vec<(f64, f64)>)],
    marks: &[(String, (f64, f64))],
) -> Result<[PathBuf; 2], String> {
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
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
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
        legend(&mut ctx, false).map_err(e)?;
        root.present().map_err(e)
    }
    write_pair(
        prefix,
        |svg| one(SVGBackend::new(svg, SIZE).into_drawing_area(), chart, groups, marks),
        |png| one(BitMapBackend::new(png, SIZE).into_drawing_area(), chart, groups, marks),
    )
}
