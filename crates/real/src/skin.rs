//! Where the skin's pressures come from: a [`SkinSource`], so a lab plugs in what its skin
//! controller offers. Here: a TCPROS subscriber to the skin's topic (`TcprosSkin`), connected
//! straight to the publisher's TCPROS port. The messages carry no time: each sample is stamped
//! on arrival with the host's clock.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use blindgrasp_hardware::HardwareError;

use crate::tcpros::{ANY_MD5, decode_header, decode_pressures, encode_header};

/// One message of the skin: a pressure per pad, and when it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct SkinSample {
    pub arrived: Instant,
    pub pressures: Vec<f32>,
}

/// A skin controller's stream of pressures.
pub trait SkinSource: Send {
    /// The newest sample, `None` before the first; an error once the stream failed.
    fn latest(&self) -> Result<Option<SkinSample>, HardwareError>;
}

#[derive(Default)]
struct Latest {
    sample: Option<SkinSample>,
    /// Why the stream ended, once it did.
    closed: Option<String>,
}

/// A subscriber to the skin's topic over TCPROS.
pub struct TcprosSkin {
    latest: Arc<Mutex<Latest>>,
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
                let mut latest = filled.lock().expect("the skin's lock");
                latest.sample = Some(SkinSample {
                    arrived: Instant::now(),
                    pressures,
                });
            };
            filled.lock().expect("the skin's lock").closed = Some(ended);
        });
        Ok(TcprosSkin { latest })
    }
}

impl SkinSource for TcprosSkin {
    fn latest(&self) -> Result<Option<SkinSample>, HardwareError> {
        let latest = self.latest.lock().expect("the skin's lock");
        match &latest.closed {
            Some(why) => Err(HardwareError::LinkLost(format!("the skin's topic: {why}"))),
            None => Ok(latest.sample.clone()),
        }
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
