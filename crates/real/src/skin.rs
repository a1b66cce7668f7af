//! Where the skin's pressures come from: a [`SkinSource`], so a lab plugs in what its skin
//! controller offers. Here: a TCPROS subscriber to the skin's topic (`TcprosSkin`), connected
//! straight to the publisher's TCPROS port, and a replay of recorded pressures
//! (`ReplaySkin`). The messages carry no time: each sample is stamped on arrival with the
//! host's clock.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use blindgrasp_hardware::tap::{CellState, Tap};
use blindgrasp_hardware::{HardwareError, PAD_COUNT, SkinReading, Wrench};

use crate::tcpros::{ANY_MD5, decode_header, decode_pressures, encode_header};

/// One message of the skin: a pressure per pad, and when it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct SkinSample {
    pub arrived: Instant,
    pub pressures: Vec<f32>,
    /// How many samples the source has received, this one included.
    pub count: u64,
}

/// Told of every skin sample as it arrives, in the source's own thread (a recording's tap).
pub type SkinListener = Box<dyn FnMut(&SkinSample) + Send>;

/// A skin controller's stream of pressures.
pub trait SkinSource: Send {
    /// The newest sample, `None` before the first; an error once the stream failed.
    fn latest(&self) -> Result<Option<SkinSample>, HardwareError>;
    /// From now on every sample also to `listener`, as it arrives.
    fn on_sample(&self, listener: SkinListener);
}

/// What a source's thread shares with its reader.
#[derive(Default)]
struct Latest {
    sample: Option<SkinSample>,
    /// Why the stream ended, once it did.
    closed: Option<String>,
    listener: Option<SkinListener>,
}

type SharedLatest = Arc<Mutex<Latest>>;

/// `pressures` as the newest sample, arrived now.
fn arrive(latest: &SharedLatest, pressures: Vec<f32>) {
    let mut latest = latest.lock().expect("the skin's lock");
    let sample = SkinSample {
        arrived: Instant::now(),
        pressures,
        count: latest.sample.as_ref().map_or(1, |s| s.count + 1),
    };
    if let Some(listener) = latest.listener.as_mut() {
        listener(&sample);
    }
    latest.sample = Some(sample);
}

fn newest(latest: &SharedLatest, source: &str) -> Result<Option<SkinSample>, HardwareError> {
    let latest = latest.lock().expect("the skin's lock");
    match &latest.closed {
        Some(why) => Err(HardwareError::LinkLost(format!("{source}: {why}"))),
        None => Ok(latest.sample.clone()),
    }
}

fn listen(latest: &SharedLatest, listener: SkinListener) {
    latest.lock().expect("the skin's lock").listener = Some(listener);
}

/// A subscriber to the skin's topic over TCPROS.
pub struct TcprosSkin {
    latest: SharedLatest,
}

impl TcprosSkin {
    /// Subscribes to `topic` at the publisher's TCPROS address, taking any message type whose
    /// first field is the pressures (the lab's definition is not public).
    pub fn connect(
        publisher: SocketAddr,
        topic: &str,
        timeout: Duration,
    ) -> Result<TcprosSkin, HardwareError> {
        let lost = |e: &dyn std::fmt::Display| {
            HardwareError::LinkLost(format!("the skin's topic {topic} at {publisher}: {e}"))
        };
        let mut stream = TcpStream::connect_timeout(&publisher, timeout).map_err(|e| lost(&e))?;
        stream.set_nodelay(true).map_err(|e| lost(&e))?;
        stream
            .set_read_timeout(Some(timeout))
            .map_err(|e| lost(&e))?;
        let header = encode_header(&[
            ("callerid", "/blindgrasp"),
            ("topic", topic),
            ("md5sum", ANY_MD5),
            ("type", "*"),
            ("tcp_nodelay", "1"),
        ]);
        stream.write_all(&header).map_err(|e| lost(&e))?;
        let reply = read_frame(&mut stream).map_err(|e| lost(&e))?;
        decode_header(&reply).map_err(|e| lost(&e))?;
        stream.set_read_timeout(None).map_err(|e| lost(&e))?;
        let latest = Arc::new(Mutex::new(Latest::default()));
        let filled = Arc::clone(&latest);
        std::thread::spawn(move || {
            let ended = loop {
                let body = match read_frame(&mut stream) {
                    Ok(body) => body,
                    Err(e) => break e.to_string(),
                };
                let pressures = match decode_pressures(&body) {
                    Ok(pressures) => pressures,
                    Err(e) => break e.to_string(),
                };
                arrive(&filled, pressures);
            };
            filled.lock().expect("the skin's lock").closed = Some(ended);
        });
        Ok(TcprosSkin { latest })
    }
}

impl SkinSource for TcprosSkin {
    fn latest(&self) -> Result<Option<SkinSample>, HardwareError> {
        newest(&self.latest, "the skin's topic")
    }

    fn on_sample(&self, listener: SkinListener) {
        listen(&self.latest, listener);
    }
}

/// One recorded sample: seconds from the recording's start, a pressure per pad.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedSkin {
    pub after_s: f64,
    pub pressures: Vec<f32>,
}

/// Recorded pressures played again in the host's time from when it starts: a skin for a cell
/// whose own is not wired yet (or a touch replayed on purpose). When the recording ends the
/// source ends, so a motion that watches the skin then stops, as on a lost topic.
pub struct ReplaySkin {
    latest: SharedLatest,
}

impl ReplaySkin {
    /// Starts playing `samples` (in time order) now.
    pub fn start(samples: Vec<RecordedSkin>) -> ReplaySkin {
        let latest: SharedLatest = Arc::default();
        let filled = Arc::clone(&latest);
        std::thread::spawn(move || {
            let started = Instant::now();
            let mut end_s = 0.0;
            for sample in samples {
                let due = started + Duration::from_secs_f64(sample.after_s.max(0.0));
                std::thread::sleep(due.saturating_duration_since(Instant::now()));
                arrive(&filled, sample.pressures);
                end_s = sample.after_s;
            }
            filled.lock().expect("the skin's lock").closed =
                Some(format!("the recording ended at {end_s:.3} s"));
        });
        ReplaySkin { latest }
    }

    /// A recording's text: a header line, then `seconds,pressure,pressure,…` per line, in
    /// time order (what `SkinLog` writes: `run --cell --out DIR` leaves one as `skin.csv`). An error names the line.
    pub fn parse(text: &str) -> Result<Vec<RecordedSkin>, String> {
        let mut samples: Vec<RecordedSkin> = Vec::new();
        for (number, line) in text.lines().enumerate().skip(1) {
            let line_no = number + 1;
            if line.trim().is_empty() {
                continue;
            }
            let mut fields = line.split(',').map(str::trim);
            let after_s: f64 = fields
                .next()
                .and_then(|t| t.parse().ok())
                .filter(|t: &f64| t.is_finite())
                .ok_or_else(|| format!("line {line_no}: the first field is not seconds"))?;
            let pressures = fields
                .map(|p| p.parse::<f32>())
                .collect::<Result<Vec<f32>, _>>()
                .map_err(|e| format!("line {line_no}: a pressure: {e}"))?;
            if samples.last().is_some_and(|last| last.after_s > after_s) {
                return Err(format!("line {line_no}: earlier than the line before"));
            }
            samples.push(RecordedSkin { after_s, pressures });
        }
        if samples.is_empty() {
            return Err("no samples after the header line".into());
        }
        Ok(samples)
    }
}

impl SkinSource for ReplaySkin {
    fn latest(&self) -> Result<Option<SkinSample>, HardwareError> {
        newest(&self.latest, "the skin's replay")
    }

    fn on_sample(&self, listener: SkinListener) {
        listen(&self.latest, listener);
    }
}

/// The longest frame taken: a skin message is a few dozen bytes, a header a few hundred.
const MAX_FRAME_BYTES: usize = 1 << 20;

/// One length-prefixed frame's body.
pub fn read_frame(stream: &mut TcpStream) -> std::io::Result<Vec<u8>> {
    let mut length = [0u8; 4];
    stream.read_exact(&mut length)?;
    let length = u32::from_le_bytes(length) as usize;
    if length > MAX_FRAME_BYTES {
        return Err(std::io::Error::other(format!(
            "a frame of {length} bytes: not the skin's topic"
        )));
    }
    let mut body = vec![0u8; length];
    stream.read_exact(&mut body)?;
    Ok(body)
}

/// Every skin sample a tap sees, in the text `ReplaySkin::parse` reads: seconds from the
/// first sample, then each pad's pressure (`NaN` for a lost one). Each line is flushed as it
/// is written, so a crash keeps every sample before it.
pub struct SkinLog<W: Write + Send> {
    out: W,
    first_s: Option<f64>,
    /// The first write that failed; later samples are dropped.
    pub failed: Option<std::io::Error>,
}

impl<W: Write + Send> SkinLog<W> {
    pub fn new(mut out: W) -> SkinLog<W> {
        let header: Vec<String> = std::iter::once("time_s".to_string())
            .chain((0..PAD_COUNT).map(|pad| format!("pad_{pad}")))
            .collect();
        let failed = writeln!(out, "{}", header.join(",")).err();
        SkinLog {
            out,
            first_s: None,
            failed,
        }
    }

    fn line(&mut self, reading: &SkinReading) -> std::io::Result<()> {
        let first_s = *self.first_s.get_or_insert(reading.time_s);
        write!(self.out, "{:.6}", reading.time_s - first_s)?;
        for pad in &reading.pads {
            // f32 is what the topic carries; through f64 and back it is exact.
            write!(self.out, ",{}", pad.pressure())?;
        }
        writeln!(self.out)?;
        self.out.flush()
    }
}

impl<W: Write + Send> Tap for SkinLog<W> {
    fn skin_sample(&mut self, reading: &SkinReading, _: &CellState) {
        if self.failed.is_none() {
            self.failed = self.line(reading).err();
        }
    }
    fn wrench_sample(&mut self, _: &Wrench) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use blindgrasp_hardware::PadReading;
    use blindgrasp_model::Joints;

    fn reading(time_s: f64, values: [Option<f64>; PAD_COUNT]) -> SkinReading {
        SkinReading {
            time_s,
            pads: values.map(|value| PadReading {
                value,
                touched: false,
            }),
        }
    }

    #[test]
    fn a_skin_log_reads_back_as_the_replay_it_is() {
        let mut log = SkinLog::new(Vec::new());
        let state = CellState {
            time_s: 0.0,
            joints: Joints([0.0; 6]),
            finger_openings_m: [0.05; 2],
            objects: &[],
        };
        let mut values = [Some(0.25); PAD_COUNT];
        log.skin_sample(&reading(12.5, values), &state);
        values[3] = None;
        values[9] = Some(31.125);
        log.skin_sample(&reading(12.5 + 1.0 / 30.0, values), &state);
        assert!(log.failed.is_none());
        let text = String::from_utf8(log.out).unwrap();
        let replay = ReplaySkin::parse(&text).unwrap();
        assert_eq!(replay.len(), 2);
        assert_eq!(replay[0].after_s, 0.0);
        assert!((replay[1].after_s - 1.0 / 30.0).abs() < 1e-6);
        assert_eq!(replay[1].pressures[9], 31.125);
        assert!(replay[1].pressures[3].is_nan(), "a lost pad stays lost");
        assert_eq!(replay[1].pressures.len(), PAD_COUNT);
    }

    #[test]
    fn a_bad_recording_is_refused_by_its_line() {
        let header = "time_s,pad_0\n";
        let refused = |body: &str| ReplaySkin::parse(&format!("{header}{body}")).unwrap_err();
        assert!(refused("").contains("no samples"));
        assert!(refused("0.0,1.0\nsoon,1.0\n").starts_with("line 3"));
        assert!(refused("0.0,x\n").starts_with("line 2"));
        assert!(refused("0.5,1.0\n0.2,1.0\n").contains("earlier"));
    }

    #[test]
    fn a_replay_plays_in_time_and_then_ends() {
        let samples = (0..3)
            .map(|i| RecordedSkin {
                after_s: 0.05 * f64::from(i),
                pressures: vec![i as f32],
            })
            .collect();
        let heard = Arc::new(Mutex::new(Vec::new()));
        let replay = ReplaySkin::start(samples);
        let listening = Arc::clone(&heard);
        replay.on_sample(Box::new(move |s| {
            listening.lock().unwrap().push(s.pressures[0])
        }));
        std::thread::sleep(Duration::from_millis(60));
        let midway = replay.latest().unwrap().unwrap().pressures[0];
        assert!(midway == 1.0 || midway == 0.0, "{midway}");
        std::thread::sleep(Duration::from_millis(200));
        let ended = replay.latest().unwrap_err().to_string();
        assert!(ended.contains("ended at 0.100 s"), "{ended}");
        assert!(heard.lock().unwrap().contains(&2.0));
    }
}
