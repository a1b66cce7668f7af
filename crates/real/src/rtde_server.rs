//! The controller's side of RTDE, for a virtual cell: one client session answered as a UR
//! controller answers it — the protocol version, the controller's version, an output recipe
//! typed from the controller's field table, input recipes — then, once started, a data package
//! of the output recipe every period of its rate, each field's value asked of a `State` at
//! that controller time.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use crate::rtde::{
    ControllerVersion, FieldType, Package, PackageReader, PackageType, Recipe, RtdeError, Value,
    setup_names,
};
use crate::rtde_fields::field_type;

/// What the virtual controller reports, and what it does with the inputs it is sent.
pub trait State {
    /// The controller's clock reached `time_s`: before a data package's values are asked.
    fn advance(&mut self, _time_s: f64) {}

    fn value(&mut self, name: &str, kind: FieldType, time_s: f64) -> Value;

    /// An input data package of `recipe`.
    fn receive(&mut self, _recipe: &Recipe, _values: &[Value]) {}

    /// How many of this session's data packages the client is done with (`lock_step`): a
    /// lock-stepped session sends package n only once this is n.
    fn acknowledged(&mut self) -> u64 {
        u64::MAX
    }
}

/// The controller a virtual cell says it is: an e-Series on PolyScope 5.15 (500 Hz).
pub const CONTROLLER_VERSION: ControllerVersion = ControllerVersion {
    major: 5,
    minor: 15,
    bugfix: 0,
    build: 0,
};

/// The controller's clock at connect: above 40 s, which urcl's boot check waits for
/// (`rtde_client.cpp` `isRobotBooted`: "if the robot has been up for more then 40 seconds").
pub const START_TIME_S: f64 = 50.0;

/// A session's end: the client left, or spoke something that is not RTDE.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error("the RTDE client's connection: {0}")]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Rtde(#[from] RtdeError),
}

/// How the virtual controller's clock runs against the wall's: `time_scale` controller
/// seconds a wall second at most (1: a real controller's pace). The clock counts data
/// packages, so a state that cannot keep up slows the clock, never skips its samples.
/// Lock-stepped, each package also waits for the client to be done with the one before
/// (`crate::lock_step`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pace {
    pub time_scale: f64,
    pub lock_step: bool,
}

impl Pace {
    pub const REAL_TIME: Pace = Pace {
        time_scale: 1.0,
        lock_step: false,
    };
}

/// How long a lock-stepped session waits between looks at its client's acknowledgement.
const ACK_POLL: Duration = Duration::from_micros(50);

/// How long an idle session waits for its client at a time.
const IDLE_WAIT: Duration = Duration::from_millis(100);

/// Serves one client until it disconnects.
pub fn serve(
    mut stream: TcpStream,
    version: ControllerVersion,
    state: &mut dyn State,
    pace: Pace,
) -> Result<(), SessionError> {
    stream.set_nodelay(true)?;
    let mut packages_sent: u64 = 0;
    let mut reader = PackageReader::default();
    let mut outputs: Option<(Recipe, f64)> = None;
    let mut inputs: Vec<Recipe> = Vec::new();
    let mut streaming = false;
    let mut next_send = Instant::now();
    let mut buffer = [0u8; 4096];
    stream.set_read_timeout(Some(IDLE_WAIT))?;
    let mut nonblocking = false;
    loop {
        // Streaming, sleep until the next data package is due and then take what the client
        // sent without waiting: a socket's read timeout keeps the kernel's tick (4 ms at
        // 250 Hz), too coarse for a 2 ms period. Idle, wait for the client.
        if streaming {
            std::thread::sleep(next_send.saturating_duration_since(Instant::now()));
        }
        if nonblocking != streaming {
            stream.set_nonblocking(streaming)?;
            nonblocking = streaming;
        }
        match stream.read(&mut buffer) {
            Ok(0) => return Ok(()),
            Ok(n) => reader.push(&buffer[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => return Ok(()),
            Err(e) => return Err(e.into()),
        }
        while let Some(package) = reader.next_package() {
            let package = package?;
            let reply = match package.kind {
                PackageType::RequestProtocolVersion => vec![1],
                PackageType::GetUrControlVersion => version.encode(),
                PackageType::SetupOutputs => {
                    let (rate_hz, names) = output_setup(&package.payload, &version)?;
                    let (recipe, reply) = setup(1, &names);
                    outputs = recipe.map(|recipe| (recipe, rate_hz));
                    reply
                }
                PackageType::SetupInputs => {
                    let id = u8::try_from(inputs.len() + 1).unwrap_or(u8::MAX);
                    let (recipe, reply) = setup(id, &setup_names(&package.payload)?);
                    inputs.extend(recipe);
                    reply
                }
                PackageType::Start => {
                    streaming = outputs.is_some();
                    next_send = Instant::now();
                    vec![u8::from(streaming)]
                }
                PackageType::Pause => {
                    streaming = false;
                    vec![1]
                }
                PackageType::DataPackage => {
                    let id = package.payload.first().copied();
                    if let Some(recipe) = inputs.iter().find(|r| Some(r.id) == id) {
                        state.receive(recipe, &recipe.unpack(&package.payload)?);
                    }
                    continue;
                }
                PackageType::TextMessage => continue,
            };
            send(&mut stream, &Package::new(package.kind, reply).encode()?)?;
        }
        let waiting_for_client = pace.lock_step && state.acknowledged() < packages_sent;
        if waiting_for_client && streaming {
            std::thread::sleep(ACK_POLL);
            continue;
        }
        if let (true, Some((recipe, rate_hz))) = (streaming, &outputs)
            && Instant::now() >= next_send
        {
            let time_s = START_TIME_S + packages_sent as f64 / rate_hz;
            packages_sent += 1;
            state.advance(time_s);
            let values: Vec<Value> = recipe
                .fields
                .iter()
                .map(|(name, kind)| state.value(name, *kind, time_s))
                .collect();
            send(&mut stream, &recipe.pack(&values)?.encode()?)?;
            let period = Duration::from_secs_f64(1.0 / (rate_hz * pace.time_scale));
            // Lock-stepped, a client's pause is no debt to make up in a burst.
            next_send = if pace.lock_step {
                Instant::now() + period
            } else {
                next_send + period
            };
        }
    }
}

/// Writes all of `bytes` on a socket that may be non-blocking; a client that takes none of
/// them for [`STALLED_CLIENT`] is gone, as a real controller drops a client that stops
/// reading.
fn send(stream: &mut TcpStream, bytes: &[u8]) -> std::io::Result<()> {
    let mut rest = bytes;
    let mut stalled_since = None;
    while !rest.is_empty() {
        match stream.write(rest) {
            Ok(0) => return Err(std::io::ErrorKind::WriteZero.into()),
            Ok(n) => {
                rest = &rest[n..];
                stalled_since = None;
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                let since = *stalled_since.get_or_insert_with(Instant::now);
                if since.elapsed() > STALLED_CLIENT {
                    return Err(std::io::ErrorKind::TimedOut.into());
                }
                std::thread::sleep(Duration::from_micros(100));
            }
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// How long a client may take nothing the controller sends.
const STALLED_CLIENT: Duration = Duration::from_secs(1);

/// An output setup's rate, up to the controller's, and its names.
fn output_setup(
    payload: &[u8],
    version: &ControllerVersion,
) -> Result<(f64, Vec<String>), RtdeError> {
    let (rate, names) = payload
        .split_at_checked(8)
        .ok_or(RtdeError::PayloadLength {
            kind: PackageType::SetupOutputs,
            expected: 8,
            got: payload.len(),
        })?;
    let rate_hz = f64::from_be_bytes(rate.try_into().expect("eight bytes"));
    Ok((
        rate_hz.clamp(1.0, version.max_frequency_hz()),
        setup_names(names)?,
    ))
}

/// The recipe of `names` and the reply to its setup: every name typed from the controller's
/// table; with a name it does not know, no recipe, and `NOT_FOUND` in that name's place.
fn setup(id: u8, names: &[String]) -> (Option<Recipe>, Vec<u8>) {
    let types: Vec<Option<FieldType>> = names.iter().map(|n| field_type(n)).collect();
    if types.iter().all(Option::is_some) {
        let fields = names
            .iter()
            .cloned()
            .zip(types.into_iter().flatten())
            .collect();
        let recipe = Recipe { id, fields };
        let reply = recipe.reply();
        return (Some(recipe), reply);
    }
    let listed: Vec<&str> = types
        .iter()
        .map(|t| t.map_or("NOT_FOUND", FieldType::name))
        .collect();
    let mut reply = vec![id];
    reply.extend_from_slice(listed.join(",").as_bytes());
    (None, reply)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rtde::request;
    use std::net::TcpListener;

    struct Clock;

    impl State for Clock {
        fn value(&mut self, name: &str, kind: FieldType, time_s: f64) -> Value {
            match name {
                "timestamp" => Value::Double(time_s),
                _ => Value::zero(kind),
            }
        }
    }

    /// Sends `package`, then reads packages until one of `kind` comes.
    fn ask(stream: &mut TcpStream, reader: &mut PackageReader, package: Package) -> Package {
        stream.write_all(&package.encode().unwrap()).unwrap();
        let kind = package.kind;
        let mut buffer = [0u8; 4096];
        loop {
            if let Some(read) = reader.next_package() {
                let read = read.unwrap();
                if read.kind == kind {
                    return read;
                }
                continue;
            }
            let n = stream.read(&mut buffer).unwrap();
            assert!(n > 0, "the server hung up");
            reader.push(&buffer[..n]);
        }
    }

    #[test]
    fn a_client_sets_up_a_recipe_and_receives_it_at_its_rate() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let address = listener.local_addr().unwrap();
        let version = CONTROLLER_VERSION;
        let server = std::thread::spawn(move || {
            let (stream, _) = listener.accept().unwrap();
            serve(stream, version, &mut Clock, Pace::REAL_TIME).unwrap();
        });
        let mut stream = TcpStream::connect(address).unwrap();
        let mut reader = PackageReader::default();
        let accepted = ask(&mut stream, &mut reader, request::protocol_version(2));
        assert_eq!(accepted.payload, [1]);
        let asked = ask(&mut stream, &mut reader, request::controller_version());
        assert_eq!(ControllerVersion::decode(&asked.payload), Ok(version));
        let unknown = ask(
            &mut stream,
            &mut reader,
            request::setup_outputs(500.0, &["timestamp", "no_such_field"]),
        );
        assert_eq!(
            Recipe::from_reply(&["timestamp", "no_such_field"], &unknown.payload),
            Err(RtdeError::NotFound("no_such_field".into()))
        );
        let names = ["timestamp", "actual_q", "safety_status_bits"];
        let setup = ask(
            &mut stream,
            &mut reader,
            request::setup_outputs(125.0, &names),
        );
        let recipe = Recipe::from_reply(&names, &setup.payload).unwrap();
        assert_eq!(
            recipe.fields.iter().map(|(_, t)| *t).collect::<Vec<_>>(),
            [FieldType::Double, FieldType::Vector6d, FieldType::Uint32]
        );
        assert_eq!(ask(&mut stream, &mut reader, request::start()).payload, [1]);
        let times: Vec<f64> = (0..5)
            .map(|_| {
                let data = ask(
                    &mut stream,
                    &mut reader,
                    Package::new(PackageType::DataPackage, vec![]),
                );
                match recipe.unpack(&data.payload).unwrap()[0] {
                    Value::Double(t) => t,
                    other => panic!("{other:?}"),
                }
            })
            .collect();
        assert!(times[0] >= START_TIME_S);
        // One package a period of 8 ms, in order.
        assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
        drop(stream);
        server.join().unwrap();
    }
}
