//! How much Table II depends on what we do not know of the world: each uncertain physical
//! value moved to either end of its range, one at a time, the rest nominal (the `physical`
//! world, the lab's sensors), and the four protocols of Table II run at each end. The result
//! is a tornado chart: for each value, how far each protocol's success moves.

use std::collections::BTreeMap;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use blindgrasp_model::objects::ObjectKind;
use blindgrasp_model::scene::SensorSettings;
use blindgrasp_model::world::{MassDistribution, World};

use crate::campaign::Sensors;
use crate::font::FAMILY as FONT_FAMILY;
use crate::protocol::Experiment;
use crate::summary::ExperimentSummary;

/// The protocols of Table II.
pub const PROTOCOLS: [Experiment; 4] = [
    Experiment::Position,
    Experiment::Shape,
    Experiment::Pairs,
    Experiment::Triples,
];

/// An uncertain value of the world, and the range it is moved across.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Parameter {
    /// Every object's mass ×0.75 and ×1.25: the paper gives its filled objects "circa from
    /// 450 g to 1000 g", not each one's.
    Mass,
    /// Every object's friction against rubber 0.6 and 1.0: cardboard, plastic and wood on
    /// rubber.
    Friction,
    /// The hollow objects' stones: none (the mass spread evenly, as a full bottle's contents)
    /// to all but a tenth of the mass (an emptied container, its shell a tenth).
    Fill,
    /// The wrist force noise σ, 2 and 6 N: around the UR5's measured 3.6 N and the UR10e
    /// datasheet's 5 N precision.
    FtNoise,
    /// The contact springs' natural frequency ×0.5 and ×2: the engine's own default (30 Hz
    /// between moving bodies) to twice ours.
    ContactSoftness,
}

impl Parameter {
    pub const ALL: [Parameter; 5] = [
        Parameter::Mass,
        Parameter::Friction,
        Parameter::Fill,
        Parameter::FtNoise,
        Parameter::ContactSoftness,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Parameter::Mass => "mass",
            Parameter::Friction => "friction",
            Parameter::Fill => "fill",
            Parameter::FtNoise => "ft-noise",
            Parameter::ContactSoftness => "contact-softness",
        }
    }

    /// The range, as the chart's labels say it: low end, high end.
    pub fn ends(self) -> (&'static str, &'static str) {
        match self {
            Parameter::Mass => ("×0.75", "×1.25"),
            Parameter::Friction => ("0.6", "1.0"),
            Parameter::Fill => ("no stones", "shell 10 %"),
            Parameter::FtNoise => ("σ 2 N", "σ 6 N"),
            Parameter::ContactSoftness => ("×0.5 Hz", "×2 Hz"),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum End {
    Low,
    High,
}

/// One run of the protocols: a world and sensors, named for its folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// `None`: the nominal world.
    pub moved: Option<(Parameter, End)>,
    pub world: World,
    pub sensors: Sensors,
}

impl Variant {
    /// The folder its runs go in: `nominal`, `mass-low`, …
    pub fn folder(&self) -> String {
        match self.moved {
            None => "nominal".into(),
            Some((parameter, end)) => format!(
                "{}-{}",
                parameter.name(),
                match end {
                    End::Low => "low",
                    End::High => "high",
                }
            ),
        }
    }
}

/// The nominal world, then each parameter at its low and high end.
pub fn variants() -> Vec<Variant> {
    let nominal = Variant {
        moved: None,
        world: World::physical(),
        sensors: Sensors {
            name: "lab".into(),
            settings: SensorSettings::LAB,
        },
    };
    let mut all = vec![nominal.clone()];
    for parameter in Parameter::ALL {
        for end in [End::Low, End::High] {
            let mut variant = nominal.clone();
            variant.moved = Some((parameter, end));
            moved(&mut variant, parameter, end);
            variant.world.name = variant.folder();
            all.push(variant);
        }
    }
    all
}

fn moved(variant: &mut Variant, parameter: Parameter, end: End) {
    let low = end == End::Low;
    let config = &mut variant.world.config;
    match parameter {
        Parameter::Mass => {
            let factor = if low { 0.75 } else { 1.25 };
            for kind in ObjectKind::YCB {
                let object = config.objects.of_mut(kind).expect("a YCB kind");
                object.mass_kg *= factor;
                if let MassDistribution::Filled { shell_mass_kg, .. } = &mut object.distribution {
                    *shell_mass_kg = shell_mass_kg.min(object.mass_kg);
                }
            }
        }
        Parameter::Friction => {
            let friction = if low { 0.6 } else { 1.0 };
            for kind in ObjectKind::YCB {
                config
                    .objects
                    .of_mut(kind)
                    .expect("a YCB kind")
                    .surface
                    .friction = friction;
            }
            config.objects.generic.surface.friction = friction;
        }
        Parameter::Fill => {
            let hollow = [
                ObjectKind::ChipsCan,
                ObjectKind::MustardBottle,
                ObjectKind::BleachCleanser,
                ObjectKind::WindexBottle,
            ];
            for kind in hollow {
                let object = config.objects.of_mut(kind).expect("a YCB kind");
                object.distribution = if low {
                    MassDistribution::Uniform
                } else {
                    MassDistribution::Filled {
                        shell_mass_kg: 0.1 * object.mass_kg,
                        fill_density_kg_m3: blindgrasp_model::world::GRAVEL_BULK_DENSITY_KG_M3,
                        wall_m: blindgrasp_model::world::CONTAINER_WALL_M,
                    }
                };
            }
        }
        Parameter::FtNoise => {
            let sigma = if low { 2.0 } else { 6.0 };
            variant.sensors = Sensors {
                name: format!("lab-ft-{sigma}"),
                settings: SensorSettings {
                    ft_noise_n: sigma,
                    ..SensorSettings::LAB
                },
            };
        }
        Parameter::ContactSoftness => {
            let factor = if low { 0.5 } else { 2.0 };
            config.contact.moving.natural_frequency_hz *= factor;
            config.contact.fixed.natural_frequency_hz *= factor;
        }
    }
}

/// Each variant's Table II for one method: protocol name → (success, low, high of the 95 %
/// interval).
pub type Table2 = BTreeMap<String, [f64; 3]>;

/// The four protocols' success of a summary.
pub fn table2(summary: &BTreeMap<String, ExperimentSummary>) -> Table2 {
    PROTOCOLS
        .iter()
        .filter_map(|e| {
            let group = &summary.get(e.name())?.overall;
            let s = &group.success;
            Some((e.name().to_string(), [s.rate, s.low_95, s.high_95]))
        })
        .collect()
}

/// A method's sensitivity: the nominal Table II and each moved one.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSensitivity {
    pub method: String,
    pub nominal: Table2,
    pub moved: BTreeMap<(Parameter, End), Table2>,
}

/// The markdown table of every method's swings, percentage points from the nominal.
pub fn render(methods: &[MethodSensitivity], provenance: &str) -> String {
    use std::fmt::Write;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# How much Table II depends on what we do not know of the world\n\n{provenance}\n\n\
         Each value moved to either end of its range, one at a time, the rest the `physical` \
         world and the lab's sensors; success in %, the nominal's 95 % interval beside it, and \
         each end's change from the nominal in points. `tornado.png` draws the same.\n"
    );
    for m in methods {
        let _ = writeln!(md, "## `{}`\n", m.method);
        let names: Vec<&str> = PROTOCOLS.iter().map(|e| e.name()).collect();
        let _ = writeln!(
            md,
            "| | {} |\n|---|{}",
            names.join(" | "),
            "---|".repeat(names.len())
        );
        let cell = |t: &Table2, name: &str| {
            t.get(name).map_or("–".into(), |[r, lo, hi]| {
                format!("{:.1} % ({:.1}–{:.1})", 100.0 * r, 100.0 * lo, 100.0 * hi)
            })
        };
        let row: Vec<String> = names.iter().map(|n| cell(&m.nominal, n)).collect();
        let _ = writeln!(md, "| nominal | {} |", row.join(" | "));
        for parameter in Parameter::ALL {
            for (end, label) in [
                (End::Low, parameter.ends().0),
                (End::High, parameter.ends().1),
            ] {
                let Some(t) = m.moved.get(&(parameter, end)) else {
                    continue;
                };
                let row: Vec<String> = names
                    .iter()
                    .map(|n| match (t.get(*n), m.nominal.get(*n)) {
                        (Some([r, ..]), Some([nominal, ..])) => {
                            format!("{:.1} % ({:+.1})", 100.0 * r, 100.0 * (r - nominal))
                        }
                        _ => "–".into(),
                    })
                    .collect();
                let _ = writeln!(md, "| {} {label} | {} |", parameter.name(), row.join(" | "));
            }
        }
        let _ = writeln!(md);
    }
    md
}

/// The tornado chart: a row of panels per method, a panel per protocol, a bar per value from
/// its low end's success to its high end's, across the nominal's (a line, its interval
/// shaded); as PNG and SVG.
pub fn draw(methods: &[MethodSensitivity], png: &Path, svg: &Path) -> Result<(), String> {
    if !crate::font::register() {
        return Err("the embedded font does not load".into());
    }
    let size = (1200, 80 + 210 * methods.len().max(1) as u32);
    {
        let root = BitMapBackend::new(png, size).into_drawing_area();
        draw_on(methods, &root).map_err(|e| format!("{}: {e}", png.display()))?;
        root.present()
            .map_err(|e| format!("{}: {e}", png.display()))?;
    }
    let root = SVGBackend::new(svg, size).into_drawing_area();
    draw_on(methods, &root).map_err(|e| format!("{}: {e}", svg.display()))?;
    root.present()
        .map_err(|e| format!("{}: {e}", svg.display()))?;
    Ok(())
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn draw_on<DB: DrawingBackend>(
    methods: &[MethodSensitivity],
    root: &DrawingArea<DB, Shift>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (title, body) = root.split_vertically(40);
    title.draw_text(
        "Table II with each world value at either end of its range (blue: low end, orange: high)",
        &(FONT_FAMILY, 18).into_font().color(&BLACK),
        (10, 10),
    )?;
    let rows = body.split_evenly((methods.len().max(1), PROTOCOLS.len()));
    for (i, m) in methods.iter().enumerate() {
        for (j, protocol) in PROTOCOLS.iter().enumerate() {
            panel(m, protocol.name(), j == 0, &rows[i * PROTOCOLS.len() + j])?;
        }
    }
    Ok(())
}

fn panel<DB: DrawingBackend>(
    m: &MethodSensitivity,
    protocol: &str,
    first: bool,
    area: &DrawingArea<DB, Shift>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let Some(&[nominal, low_95, high_95]) = m.nominal.get(protocol) else {
        return Ok(());
    };
    let values: Vec<f64> = m
        .moved
        .values()
        .filter_map(|t| t.get(protocol).map(|v| v[0]))
        .chain([nominal, low_95, high_95])
        .collect();
    let lo = values.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let pad = ((hi - lo) * 0.1).max(0.02);
    let x_range = (100.0 * (lo - pad)).max(0.0)..(100.0 * (hi + pad)).min(100.0);
    let labels: Vec<String> = Parameter::ALL
        .iter()
        .map(|p| format!("{} {}/{}", p.name(), p.ends().0, p.ends().1))
        .collect();
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("{} — {protocol}", m.method),
            (FONT_FAMILY, 14).into_font(),
        )
        .margin(6)
        .x_label_area_size(22)
        .y_label_area_size(if first { 190 } else { 10 })
        .build_cartesian_2d(x_range, 0.0..labels.len() as f64)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .x_labels(5)
        .x_label_formatter(&|x| format!("{x:.0} %"))
        .y_labels(2 * labels.len() + 1)
        .y_label_formatter(&|y| {
            let k = (y - 0.5).round();
            if first && (y - 0.5 - k).abs() < 1e-6 && k >= 0.0 {
                labels
                    .get(k as usize)
                    .map_or(String::new(), |l| l.to_string())
            } else {
                String::new()
            }
        })
        .label_style((FONT_FAMILY, 11))
        .draw()?;
    let n = labels.len() as f64;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(100.0 * low_95, 0.0), (100.0 * high_95, n)],
        RGBColor(220, 220, 220).filled(),
    )))?;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(100.0 * nominal, 0.0), (100.0 * nominal, n)],
        BLACK.stroke_width(2),
    )))?;
    for (k, parameter) in Parameter::ALL.iter().enumerate() {
        let y = k as f64 + 0.5;
        for (end, colour) in [
            (End::Low, RGBColor(60, 110, 200)),
            (End::High, RGBColor(230, 130, 40)),
        ] {
            let Some(&[rate, ..]) = m
                .moved
                .get(&(*parameter, end))
                .and_then(|t| t.get(protocol))
            else {
                continue;
            };
            let (a, b) = (100.0 * nominal.min(rate), 100.0 * nominal.max(rate));
            let half = if end == End::Low { 0.3 } else { 0.15 };
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, y - half), (b.max(a + 0.05), y + half)],
                colour.mix(0.85).filled(),
            )))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_variant_moves_one_value_and_is_a_valid_world() {
        let all = variants();
        assert_eq!(all.len(), 1 + 2 * Parameter::ALL.len());
        let nominal = &all[0];
        for variant in &all[1..] {
            assert_eq!(variant.world.validate(), Ok(()), "{}", variant.folder());
            let (parameter, _) = variant.moved.unwrap();
            let world_moved = variant.world.config != nominal.world.config;
            let sensors_moved = variant.sensors != nominal.sensors;
            assert_eq!(
                world_moved,
                parameter != Parameter::FtNoise,
                "{}",
                variant.folder()
            );
            assert_eq!(
                sensors_moved,
                parameter == Parameter::FtNoise,
                "{}",
                variant.folder()
            );
        }
        let folders: std::collections::HashSet<String> = all.iter().map(Variant::folder).collect();
        assert_eq!(folders.len(), all.len());
    }

    #[test]
    fn the_table_and_the_chart_show_each_ends_swing() {
        let table = |rate: f64| -> Table2 {
            PROTOCOLS
                .iter()
                .map(|e| (e.name().to_string(), [rate, rate - 0.05, rate + 0.05]))
                .collect()
        };
        let mut moved = BTreeMap::new();
        moved.insert((Parameter::FtNoise, End::High), table(0.60));
        moved.insert((Parameter::FtNoise, End::Low), table(0.82));
        let methods = [MethodSensitivity {
            method: "tuned".into(),
            nominal: table(0.80),
            moved,
        }];
        let md = render(&methods, "test");
        assert!(md.contains("| ft-noise σ 6 N | 60.0 % (-20.0)"), "{md}");
        assert!(md.contains("| ft-noise σ 2 N | 82.0 % (+2.0)"), "{md}");
        let dir = std::env::temp_dir().join(format!("blindgrasp-tornado-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (png, svg) = (dir.join("tornado.png"), dir.join("tornado.svg"));
        draw(&methods, &png, &svg).unwrap();
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
        let svg_text = std::fs::read_to_string(&svg).unwrap();
        assert!(svg_text.contains("ft-noise"), "the value's label is drawn");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
