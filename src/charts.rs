//! The report charts, drawn with plotters: the CLI's side of [`explore::Charts`].

use crate::plot::{self, register_font, Figure};
use anyhow::Result;
use eda::area::UnitArea;
use explore::area::AreaRun;
use explore::sweep::ParetoChart;
use explore::ChartError;
use hwmodel::Unit;
use plotters::prelude::*;

/// Every chart as plotters draws it (SVG, and PNG beside it where a report has both).
pub struct Plotters;

impl explore::Charts for Plotters {
    fn pareto(&self, chart: &ParetoChart) -> Result<Option<(String, Vec<u8>)>, ChartError> {
        Ok(Some((plot::svg(chart)?, plot::png(chart)?)))
    }
    fn area_blocks(&self, run: &AreaRun) -> Result<Option<String>, ChartError> {
        Ok(Some(block_chart(run)?))
    }
    fn area_series(&self, series: &[(i64, AreaRun)]) -> Result<Option<String>, ChartError> {
        Ok(Some(series_chart(series)?))
    }
}

const UNIT_COLOURS: [RGBColor; 3] = [
    RGBColor(90, 110, 130),
    RGBColor(20, 140, 90),
    RGBColor(200, 80, 40),
];

fn unit_colour(u: Unit) -> RGBColor {
    match u {
        Unit::Phong => UNIT_COLOURS[0],
        Unit::Proposed => UNIT_COLOURS[1],
        Unit::Classic => UNIT_COLOURS[2],
    }
}

/// Grouped bar chart: GE per block kind, one bar per unit.
fn block_chart(run: &AreaRun) -> Result<String> {
    let mut kinds: Vec<String> = Vec::new();
    for a in &run.areas {
        for b in &a.blocks {
            if !kinds.contains(&b.kind) {
                kinds.push(b.kind.clone());
            }
        }
    }
    if run.areas.iter().any(|a| a.register_bits > 0) {
        kinds.push("registers".into());
    }
    let ge = |a: &UnitArea, k: &str| {
        if k == "registers" {
            a.register_ge
        } else {
            a.kind_ge(k)
        }
    };
    let max = run
        .areas
        .iter()
        .flat_map(|a| kinds.iter().map(move |k| ge(a, k)))
        .fold(1.0, f64::max);
    let n = run.areas.len().max(1) as f64;
    let svg = {
        let mut s = String::new();
        {
            register_font();
            let root = SVGBackend::with_string(&mut s, (960, 520)).into_drawing_area();
            root.fill(&WHITE)?;
            let mut chart = ChartBuilder::on(&root)
                .caption(
                    format!(
                        "GE per block, config `{}` (Yosys, {})",
                        run.cfg.name,
                        run.liberty.label()
                    ),
                    ("sans-serif", 20),
                )
                .margin(12)
                .x_label_area_size(60)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..kinds.len() as f64, 0.0..max * 1.12)?;
            let labels = kinds.clone();
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(kinds.len() * 2 + 1)
                .x_label_formatter(&|x| {
                    let i = x.floor() as usize;
                    if (x - i as f64 - 0.5).abs() < 0.01 && i < labels.len() {
                        labels[i].clone()
                    } else {
                        String::new()
                    }
                })
                .y_desc("GE (NAND2 equivalents)")
                .draw()?;
            for (j, a) in run.areas.iter().enumerate() {
                let colour = unit_colour(a.unit);
                let bars = kinds.iter().enumerate().map(|(i, k)| {
                    let x0 = i as f64 + 0.1 + 0.8 * j as f64 / n;
                    let x1 = x0 + 0.8 / n;
                    Rectangle::new([(x0, 0.0), (x1, ge(a, k))], colour.filled())
                });
                chart
                    .draw_series(bars)?
                    .label(a.unit.name())
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour.filled())
                    });
                let values = kinds
                    .iter()
                    .enumerate()
                    .filter(|(_, k)| ge(a, k) > 0.0)
                    .map(|(i, k)| {
                        let x = i as f64 + 0.1 + 0.8 * (j as f64 + 0.5) / n;
                        Text::new(
                            format!("{:.0}", ge(a, k)),
                            (x - 0.08, ge(a, k) + max * 0.04),
                            ("sans-serif", 10),
                        )
                    });
                chart.draw_series(values)?;
            }
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.9))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
            root.present()?;
        }
        s
    };
    Ok(svg)
}

/// Line chart: total GE of each unit against vector width.
fn series_chart(series: &[(i64, AreaRun)]) -> Result<String> {
    let max = series
        .iter()
        .flat_map(|(_, r)| r.areas.iter().map(|a| a.area_ge))
        .fold(1.0, f64::max);
    let (w0, w1) = (
        series.first().map(|s| s.0).unwrap_or(8) as f64,
        series.last().map(|s| s.0).unwrap_or(16) as f64,
    );
    let mut s = String::new();
    {
        register_font();
        let root = SVGBackend::with_string(&mut s, (760, 480)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Unit area against vector width", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(w0 - 0.5..w1 + 0.5, 0.0..max * 1.1)?;
        chart
            .configure_mesh()
            .x_desc("vector width W (interpolated and normalized vectors, bits)")
            .y_desc("GE")
            .draw()?;
        for u in Unit::ALL {
            let pts: Vec<(f64, f64)> = series
                .iter()
                .filter_map(|(w, r)| {
                    r.areas
                        .iter()
                        .find(|a| a.unit == u)
                        .map(|a| (*w as f64, a.area_ge))
                })
                .collect();
            if pts.is_empty() {
                continue;
            }
            let c = unit_colour(u);
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?
                .label(u.name())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                });
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        root.present()?;
    }
    Ok(s)
}

impl Figure for ParetoChart {
    fn size(&self) -> (u32, u32) {
        (820, 520)
    }
    fn draw<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        use crate::plot::err;
        use plotters::prelude::*;
        let all: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|(_, v)| v.iter().copied())
            .collect();
        let (x0, x1) = all
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
        let (y0, y1) = all
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
        root.fill(&WHITE).map_err(err)?;
        let xlabel = if self.by_depth {
            "clock period (ps: critical path, or achieved stage delay)"
        } else {
            "area (GE)"
        };
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            // log10 of the error on a linear axis, so a range inside one decade still
            // gets labelled ticks.
            .build_cartesian_2d(
                (x0 * 0.95)..(x1 * 1.05 + 1.0),
                (y0 * 0.8).log10()..(y1 * 1.25).log10(),
            )
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc("mean |error| (output LSB, log scale)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| {
                let v = 10f64.powf(*y);
                if v >= 10.0 {
                    format!("{v:.0}")
                } else {
                    format!("{v:.3}")
                }
            })
            .draw()
            .map_err(err)?;
        let colours = [
            RGBColor(31, 119, 180),
            RGBColor(214, 39, 40),
            RGBColor(44, 160, 44),
        ];
        for (k, (name, v)) in self.series.iter().enumerate() {
            let c = colours[k % colours.len()];
            chart
                .draw_series(
                    v.iter()
                        .map(|&(x, y)| Circle::new((x, y.log10()), 3, c.filled())),
                )
                .map_err(err)?
                .label(name.clone())
                .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
            let front: Vec<(f64, f64)> = explore::sweep::pareto(v)
                .into_iter()
                .map(|i| (v[i].0, v[i].1.log10()))
                .collect();
            chart
                .draw_series(LineSeries::new(front, c.stroke_width(2)))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        Ok(())
    }
}
