//! The register protocol between the host and the program that moves the arm on the
//! controller: an order written to RTDE input registers, the program's report read from output
//! registers. Ours (UR leaves register use to the program); the upper range (24 on) leaves
//! 0–23 to fieldbuses and other clients, as ur_rtde's `FLAG_UPPER_RANGE_REGISTERS` does.
//! `docs/real-cell.md`, "The program's registers", lists them.

use crate::rtde::Value;

/// The program itself, in URScript, as the host uploads it to the controller's script port.
/// Not run here (no URScript interpreter is at hand): a test holds its registers, codes and
/// watchdog to this file's, and URSim is the first place it runs (`docs/real-cell.md`).
pub const SCRIPT: &str = include_str!("blindgrasp.script");

/// What the host asks the program for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// A joint move to `target` (rad), the leading joint at `speed` (rad/s) and `accel`.
    Joints { target: [f64; 6] },
    /// A tool move in a straight line to `target` (x, y, z in m, rotation vector in rad).
    Linear { target: [f64; 6] },
}

/// A force the program watches during a motion: the mean of `window_samples` wrist samples
/// above `threshold_n` stops the arm — its component against `motion_direction` (in the
/// controller's base, as the wrist's force is) when given, else its magnitude
/// (`hardware::StopWhen::force_against`, `force_above`; `hardware::detect::ForceDetector`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceWatch {
    pub threshold_n: f64,
    pub window_samples: u32,
    pub motion_direction: Option<[f64; 3]>,
}

/// An order: a motion with its speed, acceleration and force watch, or a stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Order {
    Move {
        motion: Motion,
        speed: f64,
        accel: f64,
        watch: Option<ForceWatch>,
    },
    Stop,
}

/// How the order in hand stands, as the program reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrderState {
    Idle,
    Moving,
    Done,
    StoppedByForce,
    Stopped,
    Refused,
}

impl OrderState {
    const CODES: [(OrderState, i32); 6] = [
        (OrderState::Idle, 0),
        (OrderState::Moving, 1),
        (OrderState::Done, 2),
        (OrderState::StoppedByForce, 3),
        (OrderState::Stopped, 4),
        (OrderState::Refused, 5),
    ];

    pub fn code(self) -> i32 {
        OrderState::CODES
            .iter()
            .find(|(s, _)| *s == self)
            .map(|(_, c)| *c)
            .expect("every state has a code")
    }

    pub fn from_code(code: i32) -> Option<OrderState> {
        OrderState::CODES
            .iter()
            .find(|(_, c)| *c == code)
            .map(|(s, _)| *s)
    }
}

/// The program's report: the order it holds (by sequence number), how it stands, and for a
/// force stop, the mean that latched it (in the controller's base) and how long after the
/// program took the order it did (URScript has no clock of the controller's: the program
/// counts its cycles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    pub sequence: i32,
    pub state: OrderState,
    pub latched_force_n: [f64; 3],
    pub latched_after_s: f64,
}

/// The input registers an order is written to, in order.
pub const ORDER_FIELDS: [&str; 15] = [
    "input_int_register_24",
    "input_int_register_25",
    "input_double_register_24",
    "input_double_register_25",
    "input_double_register_26",
    "input_double_register_27",
    "input_double_register_28",
    "input_double_register_29",
    "input_double_register_30",
    "input_double_register_31",
    "input_double_register_32",
    "input_double_register_33",
    "input_double_register_34",
    "input_double_register_35",
    "input_double_register_36",
];

/// The output registers the program reports in, in order.
/// The host's heartbeat: a counter it writes every [`HEARTBEAT_PERIOD`]. The program stops
/// the arm when the count has not changed for [`WATCHDOG`] while an order moves it.
pub const HEARTBEAT_FIELDS: [&str; 1] = ["input_int_register_26"];
/// Five beats a watchdog period: a beat or two lost to a busy host does not stop the arm.
pub const HEARTBEAT_PERIOD: std::time::Duration = std::time::Duration::from_millis(20);
/// Ours: a host quiet for this long stops the arm — within 0.1 s, as ur_rtde's default
/// watchdog (10 Hz) does.
pub const WATCHDOG: std::time::Duration = std::time::Duration::from_millis(100);

pub const REPORT_FIELDS: [&str; 6] = [
    "output_int_register_24",
    "output_int_register_25",
    "output_double_register_24",
    "output_double_register_25",
    "output_double_register_26",
    "output_double_register_27",
];

const KIND_JOINTS: i32 = 1;
const KIND_LINEAR: i32 = 2;
const KIND_STOP: i32 = 3;

impl Order {
    /// The order's register values ([`ORDER_FIELDS`]), numbered `sequence`: the program takes
    /// an order when its number changes.
    pub fn registers(&self, sequence: i32) -> Vec<Value> {
        let (kind, target, speed, accel, watch) = match *self {
            Order::Move {
                motion,
                speed,
                accel,
                watch,
            } => {
                let (kind, target) = match motion {
                    Motion::Joints { target } => (KIND_JOINTS, target),
                    Motion::Linear { target } => (KIND_LINEAR, target),
                };
                (kind, target, speed, accel, watch)
            }
            Order::Stop => (KIND_STOP, [0.0; 6], 0.0, 0.0, None),
        };
        let (threshold, window, direction) = watch.map_or((0.0, 0.0, [0.0; 3]), |w| {
            (
                w.threshold_n,
                f64::from(w.window_samples),
                w.motion_direction.unwrap_or([0.0; 3]),
            )
        });
        let mut values = vec![Value::Int32(sequence), Value::Int32(kind)];
        values.extend(target.iter().map(|&v| Value::Double(v)));
        values.extend([speed, accel, threshold, window].map(Value::Double));
        values.extend(direction.iter().map(|&v| Value::Double(v)));
        values
    }

    /// The order and its number from the registers, as the program (or a virtual cell)
    /// reads them; `None` for no order.
    pub fn from_registers(values: &[Value]) -> Option<(i32, Order)> {
        let int = |i: usize| match values.get(i) {
            Some(Value::Int32(v)) => Some(*v),
            _ => None,
        };
        let double = |i: usize| match values.get(i) {
            Some(Value::Double(v)) => Some(*v),
            _ => None,
        };
        let (sequence, kind) = (int(0)?, int(1)?);
        let doubles: Vec<f64> = (2..ORDER_FIELDS.len()).map(double).collect::<Option<_>>()?;
        let target: [f64; 6] = doubles[..6].try_into().expect("six targets");
        let (speed, accel, threshold, window) = (doubles[6], doubles[7], doubles[8], doubles[9]);
        let direction: [f64; 3] = doubles[10..13].try_into().expect("three axes");
        let watch = (threshold > 0.0).then_some(ForceWatch {
            threshold_n: threshold,
            window_samples: window.max(1.0) as u32,
            motion_direction: (direction != [0.0; 3]).then_some(direction),
        });
        let motion = match kind {
            KIND_JOINTS => Motion::Joints { target },
            KIND_LINEAR => Motion::Linear { target },
            KIND_STOP => return Some((sequence, Order::Stop)),
            // 0, no order yet, or a kind this protocol does not have.
            _ => return None,
        };
        Some((
            sequence,
            Order::Move {
                motion,
                speed,
                accel,
                watch,
            },
        ))
    }
}

impl Report {
    /// The report's register values ([`REPORT_FIELDS`]).
    pub fn registers(&self) -> Vec<Value> {
        let [x, y, z] = self.latched_force_n;
        vec![
            Value::Int32(self.sequence),
            Value::Int32(self.state.code()),
            Value::Double(x),
            Value::Double(y),
            Value::Double(z),
            Value::Double(self.latched_after_s),
        ]
    }

    /// The report from the output registers; `None` if they do not hold one.
    pub fn from_registers(values: &[Value]) -> Option<Report> {
        match values {
            [
                Value::Int32(sequence),
                Value::Int32(state),
                Value::Double(x),
                Value::Double(y),
                Value::Double(z),
                Value::Double(time),
            ] => Some(Report {
                sequence: *sequence,
                state: OrderState::from_code(*state)?,
                latched_force_n: [*x, *y, *z],
                latched_after_s: *time,
            }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rtde::FieldType;
    use crate::rtde_fields::field_type;

    /// The type a register's name says.
    fn register_type(name: &str) -> FieldType {
        if name.contains("_int_register_") {
            FieldType::Int32
        } else {
            FieldType::Double
        }
    }

    #[test]
    fn orders_and_reports_read_back_from_their_registers() {
        let orders = [
            Order::Move {
                motion: Motion::Joints {
                    target: [1.0, -1.5, 1.2, -1.2, -1.5, 0.3],
                },
                speed: 1.05,
                accel: 1.4,
                watch: None,
            },
            Order::Move {
                motion: Motion::Linear {
                    target: [0.1, 0.6, 0.04, 3.0, 0.5, 0.0],
                },
                speed: 0.05,
                accel: 1.2,
                watch: Some(ForceWatch {
                    threshold_n: 3.0,
                    window_samples: 25,
                    motion_direction: Some([0.0, -1.0, 0.0]),
                }),
            },
            Order::Stop,
        ];
        for (n, order) in orders.iter().enumerate() {
            let registers = order.registers(n as i32 + 7);
            assert_eq!(registers.len(), ORDER_FIELDS.len());
            assert_eq!(
                Order::from_registers(&registers),
                Some((n as i32 + 7, *order))
            );
        }
        // The registers are the controller's, with the types it gives them.
        for name in ORDER_FIELDS.iter().chain(&REPORT_FIELDS) {
            assert_eq!(field_type(name), Some(register_type(name)), "{name}");
        }
        let zeros: Vec<Value> = ORDER_FIELDS
            .iter()
            .map(|n| Value::zero(register_type(n)))
            .collect();
        assert_eq!(Order::from_registers(&zeros), None, "no order at start");
        let report = Report {
            sequence: 8,
            state: OrderState::StoppedByForce,
            latched_force_n: [0.5, -3.4, 0.2],
            latched_after_s: 61.25,
        };
        assert_eq!(Report::from_registers(&report.registers()), Some(report));
        assert_eq!(Report::from_registers(&[Value::Int32(1)]), None);
    }

    /// The numbers in `SCRIPT` after `pattern(` (a register's number), in order met.
    fn script_registers(pattern: &str) -> std::collections::BTreeSet<u32> {
        let mut found = std::collections::BTreeSet::new();
        for piece in SCRIPT.split(&format!("{pattern}(")).skip(1) {
            let number: String = piece.chars().take_while(char::is_ascii_digit).collect();
            let first: u32 = number.parse().expect("a register number");
            // `24 + i` over the six targets.
            let span = if piece[number.len()..].starts_with(" + i") {
                6
            } else {
                1
            };
            found.extend(first..first + span);
        }
        found
    }

    fn numbers(fields: &[&str], prefix: &str) -> std::collections::BTreeSet<u32> {
        fields
            .iter()
            .filter_map(|f| f.strip_prefix(prefix))
            .map(|n| n.parse().unwrap())
            .collect()
    }

    #[test]
    fn the_program_s_script_speaks_this_file_s_registers_and_codes() {
        let mut inputs = ORDER_FIELDS.to_vec();
        inputs.extend(HEARTBEAT_FIELDS);
        assert_eq!(
            script_registers("read_input_integer_register"),
            numbers(&inputs, "input_int_register_")
        );
        assert_eq!(
            script_registers("read_input_float_register"),
            numbers(&inputs, "input_double_register_")
        );
        assert_eq!(
            script_registers("write_output_integer_register"),
            numbers(&REPORT_FIELDS, "output_int_register_")
        );
        assert_eq!(
            script_registers("write_output_float_register"),
            numbers(&REPORT_FIELDS, "output_double_register_")
        );
        let constant = |name: &str| -> f64 {
            let line = SCRIPT
                .lines()
                .find(|l| l.trim().starts_with(&format!("global {name} = ")))
                .unwrap_or_else(|| panic!("{name} in the script"));
            line.rsplit(' ').next().unwrap().parse().unwrap()
        };
        for (name, state) in [
            ("STATE_IDLE", OrderState::Idle),
            ("STATE_MOVING", OrderState::Moving),
            ("STATE_DONE", OrderState::Done),
            ("STATE_STOPPED_BY_FORCE", OrderState::StoppedByForce),
            ("STATE_STOPPED", OrderState::Stopped),
            ("STATE_REFUSED", OrderState::Refused),
        ] {
            assert_eq!(constant(name), f64::from(state.code()), "{name}");
        }
        assert_eq!(constant("KIND_JOINTS"), f64::from(KIND_JOINTS));
        assert_eq!(constant("KIND_LINEAR"), f64::from(KIND_LINEAR));
        assert_eq!(constant("KIND_STOP"), f64::from(KIND_STOP));
        assert_eq!(constant("WATCHDOG_S"), WATCHDOG.as_secs_f64());
        assert!(
            SCRIPT.trim_end().ends_with("blindgrasp()"),
            "the program runs itself"
        );
    }
}
