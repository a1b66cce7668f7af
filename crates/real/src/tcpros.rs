//! ROS 1's TCPROS transport, as far as the skin's topic needs it, without I/O: the connection
//! header (a little-endian `u32` length, then `key=value` fields each behind their own
//! length), message frames (a length, then the message), and the skin's message, a
//! `float32[] pressures` (a `u32` count, then little-endian floats). Sources: the ROS wiki's
//! "ROS/TCPROS", "ROS/Connection Header" and "msg" pages; `docs/real-cell.md`, "AIRSKIN".

use std::collections::BTreeMap;

/// The skin's topic and type in the lab (`airskin_node.py` subscribes `/airskin_status`,
/// `airskin.msg.AirskinStatus`).
pub const SKIN_TOPIC: &str = "/airskin_status";
pub const SKIN_TYPE: &str = "airskin/AirskinStatus";
/// The message's definition as the authors' simulator has it (`AirskinStatus.msg`); the lab's
/// own package is not public.
pub const SKIN_DEFINITION: &str = "float32[] pressures";
/// The MD5 of [`SKIN_DEFINITION`], as genmsg computes it for a message of builtin fields (the
/// definition's text; `hashlib.md5(b"float32[] pressures")`).
pub const SKIN_MD5: &str = "f07803ec936ff4605f313dd88545e5bb";
/// What a subscriber that takes any type sends instead of an MD5 (rospy's `AnyMsg`).
pub const ANY_MD5: &str = "*";

/// A header or message that does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TcprosError {
    #[error("a TCPROS {0} is cut short")]
    Short(&'static str),
    #[error("a TCPROS header field has no `=`: {0:?}")]
    Field(String),
    #[error("the publisher refused: {0}")]
    Refused(String),
}

/// A connection header's fields, in one frame.
pub fn encode_header(fields: &[(&str, &str)]) -> Vec<u8> {
    let mut body = Vec::new();
    for (key, value) in fields {
        let field = format!("{key}={value}");
        body.extend_from_slice(&(field.len() as u32).to_le_bytes());
        body.extend_from_slice(field.as_bytes());
    }
    frame(&body)
}

/// A connection header's fields from its body (the bytes after its length); an `error`
/// field is the publisher's refusal.
pub fn decode_header(body: &[u8]) -> Result<BTreeMap<String, String>, TcprosError> {
    let mut fields = BTreeMap::new();
    let mut rest = body;
    while !rest.is_empty() {
        let (length, after) = split_length(rest).ok_or(TcprosError::Short("header field"))?;
        let field = after
            .get(..length)
            .ok_or(TcprosError::Short("header field"))?;
        let text = String::from_utf8_lossy(field);
        let (key, value) = text
            .split_once('=')
            .ok_or_else(|| TcprosError::Field(text.to_string()))?;
        fields.insert(key.to_owned(), value.to_owned());
        rest = &after[length..];
    }
    if let Some(error) = fields.get("error") {
        return Err(TcprosError::Refused(error.clone()));
    }
    Ok(fields)
}

/// `body` behind its length: one header or one message on the wire.
pub fn frame(body: &[u8]) -> Vec<u8> {
    let mut framed = (body.len() as u32).to_le_bytes().to_vec();
    framed.extend_from_slice(body);
    framed
}

/// A skin message's serialized body.
pub fn encode_pressures(pressures: &[f32]) -> Vec<u8> {
    let mut body = (pressures.len() as u32).to_le_bytes().to_vec();
    pressures
        .iter()
        .for_each(|p| body.extend_from_slice(&p.to_le_bytes()));
    body
}

/// A skin message's pressures from its body: its first field, whatever follows it.
pub fn decode_pressures(body: &[u8]) -> Result<Vec<f32>, TcprosError> {
    let (count, rest) = split_length(body).ok_or(TcprosError::Short("message"))?;
    let floats = rest
        .get(..count.checked_mul(4).ok_or(TcprosError::Short("message"))?)
        .ok_or(TcprosError::Short("message"))?;
    Ok(floats
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

fn split_length(bytes: &[u8]) -> Option<(usize, &[u8])> {
    let (length, rest) = bytes.split_first_chunk::<4>()?;
    Some((u32::from_le_bytes(*length) as usize, rest))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_header_is_framed_as_the_wiki_shows() {
        // "ROS/Connection Header": each field a 4-byte length then `key=value`, the whole
        // behind its own length.
        let header = encode_header(&[("topic", "/a"), ("md5sum", "*")]);
        assert_eq!(
            header,
            [
                24, 0, 0, 0, 8, 0, 0, 0, b't', b'o', b'p', b'i', b'c', b'=', b'/', b'a', 8, 0, 0,
                0, b'm', b'd', b'5', b's', b'u', b'm', b'=', b'*'
            ]
        );
        let fields = decode_header(&header[4..]).unwrap();
        assert_eq!(fields["topic"], "/a");
        assert_eq!(fields["md5sum"], "*");
        let refused = encode_header(&[("error", "no such topic")]);
        assert_eq!(
            decode_header(&refused[4..]),
            Err(TcprosError::Refused("no such topic".into()))
        );
        assert!(decode_header(&header[4..10]).is_err());
    }

    #[test]
    fn pressures_round_trip_in_little_endian() {
        let body = encode_pressures(&[1.0, -2.5]);
        assert_eq!(body, [2, 0, 0, 0, 0, 0, 0x80, 0x3F, 0, 0, 0x20, 0xC0]);
        assert_eq!(decode_pressures(&body), Ok(vec![1.0, -2.5]));
        assert!(decode_pressures(&body[..7]).is_err());
        assert!(decode_pressures(&[0xFF, 0xFF, 0xFF, 0xFF]).is_err());
    }
}
