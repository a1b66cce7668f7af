//! XML-RPC over HTTP, as far as ROS 1's master and slave APIs need it: a method call and
//! its response with integers, booleans, doubles, strings and arrays, carried by one HTTP/1.0
//! POST. Sources: the XML-RPC specification (xmlrpc.com/spec.md); the ROS wiki's "ROS/Master
//! API" and "ROS/Slave API"; Python's `xmlrpc.client`, which rospy and rosmaster use, for what
//! the other side writes.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::time::Duration;

/// An XML-RPC value.
#[derive(Debug, Clone, PartialEq)]
pub enum Xml {
    Int(i32),
    Bool(bool),
    Double(f64),
    Str(String),
    Array(Vec<Xml>),
}

impl Xml {
    pub fn str(text: &str) -> Xml {
        Xml::Str(text.to_owned())
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Xml::Str(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_int(&self) -> Option<i32> {
        match self {
            Xml::Int(i) => Some(*i),
            _ => None,
        }
    }

    pub fn as_array(&self) -> Option<&[Xml]> {
        match self {
            Xml::Array(items) => Some(items),
            _ => None,
        }
    }

    fn write(&self, out: &mut String) {
        out.push_str("<value>");
        match self {
            Xml::Int(i) => out.push_str(&format!("<int>{i}</int>")),
            Xml::Bool(b) => out.push_str(&format!("<boolean>{}</boolean>", u8::from(*b))),
            Xml::Double(d) => out.push_str(&format!("<double>{d:?}</double>")),
            Xml::Str(s) => out.push_str(&format!("<string>{}</string>", escape(s))),
            Xml::Array(items) => {
                out.push_str("<array><data>");
                items.iter().for_each(|item| item.write(out));
                out.push_str("</data></array>");
            }
        }
        out.push_str("</value>");
    }
}

/// A reply or request that is not the XML-RPC it should be.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum XmlRpcError {
    #[error("XML-RPC: {0}")]
    Malformed(String),
    #[error("XML-RPC fault: {0}")]
    Fault(String),
    #[error("XML-RPC over HTTP: {0}")]
    Http(String),
}

fn malformed(what: impl Into<String>) -> XmlRpcError {
    XmlRpcError::Malformed(what.into())
}

/// A method call's body.
pub fn call_body(method: &str, params: &[Xml]) -> String {
    let mut out = format!(
        "<?xml version=\"1.0\"?><methodCall><methodName>{}</methodName><params>",
        escape(method)
    );
    for param in params {
        out.push_str("<param>");
        param.write(&mut out);
        out.push_str("</param>");
    }
    out.push_str("</params></methodCall>");
    out
}

/// A response's body with its one value.
pub fn response_body(value: &Xml) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?><methodResponse><params><param>");
    value.write(&mut out);
    out.push_str("</param></params></methodResponse>");
    out
}

/// A method call's name and parameters.
pub fn parse_call(body: &str) -> Result<(String, Vec<Xml>), XmlRpcError> {
    let mut p = Parser::new(body);
    p.open("methodCall")?;
    p.open("methodName")?;
    let name = unescape(p.text());
    p.close("methodName")?;
    let mut params = Vec::new();
    if p.peek_open("params") {
        p.open("params")?;
        while p.peek_open("param") {
            p.open("param")?;
            params.push(p.value()?);
            p.close("param")?;
        }
        p.close("params")?;
    }
    Ok((name, params))
}

/// A response's value; a fault is an error with its string.
pub fn parse_response(body: &str) -> Result<Xml, XmlRpcError> {
    let mut p = Parser::new(body);
    p.open("methodResponse")?;
    if p.peek_open("fault") {
        p.open("fault")?;
        return Err(XmlRpcError::Fault(format!("{:?}", p.value()?)));
    }
    p.open("params")?;
    p.open("param")?;
    p.value()
}

/// Calls `method` at the XML-RPC server `uri` (`http://host:port/…`).
pub fn call(
    uri: &str,
    method: &str,
    params: &[Xml],
    timeout: Duration,
) -> Result<Xml, XmlRpcError> {
    let (address, path) = endpoint(uri)?;
    let http = |e: std::io::Error| XmlRpcError::Http(format!("{uri}: {e}"));
    let mut stream = TcpStream::connect_timeout(&address, timeout).map_err(http)?;
    stream.set_read_timeout(Some(timeout)).map_err(http)?;
    let body = call_body(method, params);
    let request = format!(
        "POST {path} HTTP/1.0\r\nHost: {address}\r\nUser-Agent: blindgrasp\r\n\
         Content-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(request.as_bytes()).map_err(http)?;
    let (status, reply) = read_http(&mut stream).map_err(http)?;
    if !status.contains(" 200") {
        return Err(XmlRpcError::Http(format!("{uri}: {status}")));
    }
    parse_response(&reply)
}

/// Answers XML-RPC calls on `listener` with `answer`, one connection at a time, until the
/// process ends.
pub fn serve(listener: TcpListener, mut answer: impl FnMut(&str, &[Xml]) -> Xml) {
    for mut stream in listener.incoming().flatten() {
        let _ = stream.set_read_timeout(Some(Duration::from_secs(5)));
        let Ok((_, body)) = read_http(&mut stream) else {
            continue;
        };
        let reply = match parse_call(&body) {
            Ok((method, params)) => answer(&method, &params),
            Err(e) => Xml::Array(vec![Xml::Int(-1), Xml::Str(e.to_string()), Xml::Int(0)]),
        };
        let body = response_body(&reply);
        let response = format!(
            "HTTP/1.0 200 OK\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        );
        let _ = stream.write_all(response.as_bytes());
    }
}

/// An HTTP message's first line and body (by its `Content-Length`, or to the end).
fn read_http(stream: &mut TcpStream) -> std::io::Result<(String, String)> {
    let mut reader = BufReader::new(stream);
    let mut first = String::new();
    reader.read_line(&mut first)?;
    let mut length = None;
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line)? == 0 || line.trim().is_empty() {
            break;
        }
        if let Some((key, value)) = line.split_once(':')
            && key.trim().eq_ignore_ascii_case("content-length")
        {
            length = value.trim().parse::<usize>().ok();
        }
    }
    let mut body = Vec::new();
    match length {
        Some(n) if n <= MAX_BODY_BYTES => {
            body.resize(n, 0);
            reader.read_exact(&mut body)?;
        }
        Some(n) => return Err(std::io::Error::other(format!("a body of {n} bytes"))),
        None => {
            reader.take(MAX_BODY_BYTES as u64).read_to_end(&mut body)?;
        }
    }
    Ok((
        first.trim().to_owned(),
        String::from_utf8_lossy(&body).into_owned(),
    ))
}

/// The longest body taken: the master's replies are a few kB.
const MAX_BODY_BYTES: usize = 1 << 20;

/// The address and path of `http://host:port/path`.
fn endpoint(uri: &str) -> Result<(SocketAddr, String), XmlRpcError> {
    let rest = uri
        .strip_prefix("http://")
        .ok_or_else(|| XmlRpcError::Http(format!("{uri}: not an http:// URI")))?;
    let (authority, path) = rest.split_once('/').unwrap_or((rest, ""));
    let address = authority
        .to_socket_addrs()
        .map_err(|e| XmlRpcError::Http(format!("{uri}: {e}")))?
        .next()
        .ok_or_else(|| XmlRpcError::Http(format!("{uri}: no address")))?;
    Ok((address, format!("/{path}")))
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// Tags and text of an XML document, read front to back; the declaration, comments and
/// whitespace between tags skipped.
struct Parser<'a> {
    rest: &'a str,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str) -> Parser<'a> {
        let mut p = Parser { rest: text };
        p.skip();
        p
    }

    fn skip(&mut self) {
        loop {
            self.rest = self.rest.trim_start();
            let end = if self.rest.starts_with("<?") {
                self.rest.find("?>").map(|i| i + 2)
            } else if self.rest.starts_with("<!--") {
                self.rest.find("-->").map(|i| i + 3)
            } else {
                return;
            };
            self.rest = &self.rest[end.unwrap_or(self.rest.len())..];
        }
    }

    fn peek_open(&self, tag: &str) -> bool {
        self.rest.starts_with(&format!("<{tag}>"))
    }

    fn peek_empty(&self, tag: &str) -> bool {
        self.rest.starts_with(&format!("<{tag}/>"))
    }

    fn expect(&mut self, token: &str) -> Result<(), XmlRpcError> {
        match self.rest.strip_prefix(token) {
            Some(rest) => {
                self.rest = rest;
                self.skip();
                Ok(())
            }
            None => Err(malformed(format!(
                "{token} expected at {:?}",
                self.rest.chars().take(40).collect::<String>()
            ))),
        }
    }

    fn open(&mut self, tag: &str) -> Result<(), XmlRpcError> {
        self.expect(&format!("<{tag}>"))
    }

    fn close(&mut self, tag: &str) -> Result<(), XmlRpcError> {
        self.expect(&format!("</{tag}>"))
    }

    /// The text up to the next tag, as written.
    fn text(&mut self) -> &'a str {
        let end = self.rest.find('<').unwrap_or(self.rest.len());
        let (text, rest) = self.rest.split_at(end);
        self.rest = rest;
        text
    }

    fn value(&mut self) -> Result<Xml, XmlRpcError> {
        self.open("value")?;
        // A value with no type tag is a string.
        if !self.rest.starts_with('<') || self.rest.starts_with("</value>") {
            let text = unescape(self.text());
            self.close("value")?;
            return Ok(Xml::Str(text));
        }
        let value = if self.peek_empty("string") {
            self.expect("<string/>")?;
            Xml::Str(String::new())
        } else if self.peek_open("array") {
            self.open("array")?;
            let mut items = Vec::new();
            if self.peek_empty("data") {
                self.expect("<data/>")?;
            } else {
                self.open("data")?;
                while self.peek_open("value") {
                    items.push(self.value()?);
                }
                self.close("data")?;
            }
            self.close("array")?;
            Xml::Array(items)
        } else {
            let tag = ["int", "i4", "boolean", "double", "string"]
                .into_iter()
                .find(|t| self.peek_open(t))
                .ok_or_else(|| malformed("an unknown value type"))?;
            self.expect(&format!("<{tag}>"))?;
            let text = unescape(self.text());
            self.close(tag)?;
            let bad = || malformed(format!("<{tag}>{text}"));
            match tag {
                "int" | "i4" => Xml::Int(text.trim().parse().map_err(|_| bad())?),
                "boolean" => Xml::Bool(text.trim() == "1"),
                "double" => Xml::Double(text.trim().parse().map_err(|_| bad())?),
                _ => Xml::Str(text),
            }
        };
        self.close("value")?;
        Ok(value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_call_round_trips_and_python_s_replies_parse() {
        let params = [
            Xml::str("/blindgrasp"),
            Xml::Array(vec![Xml::Array(vec![Xml::str("TCPROS")])]),
            Xml::Int(-3),
            Xml::Bool(true),
            Xml::Double(0.5),
            Xml::str("a < b & c"),
        ];
        let (name, parsed) = parse_call(&call_body("requestTopic", &params)).unwrap();
        assert_eq!(name, "requestTopic");
        assert_eq!(parsed, params);
        // What Python's xmlrpc.server writes for rosmaster's registerSubscriber reply.
        let python = "<?xml version='1.0'?>\n<methodResponse>\n<params>\n<param>\n\
            <value><array><data>\n<value><int>1</int></value>\n\
            <value><string>Subscribed to [/airskin_status]</string></value>\n\
            <value><array><data>\n<value><string>http://host:4242/</string></value>\n\
            </data></array></value>\n</data></array></value>\n</param>\n</params>\n\
            </methodResponse>\n";
        let reply = parse_response(python).unwrap();
        let items = reply.as_array().unwrap();
        assert_eq!(items[0].as_int(), Some(1));
        assert_eq!(
            items[2].as_array().unwrap()[0].as_str(),
            Some("http://host:4242/")
        );
        let bare = "<methodResponse><params><param><value>plain</value></param></params>\
            </methodResponse>";
        assert_eq!(parse_response(bare), Ok(Xml::str("plain")));
        let empty = "<methodResponse><params><param><value><array><data/></array></value>\
            </param></params></methodResponse>";
        assert_eq!(parse_response(empty), Ok(Xml::Array(vec![])));
        assert!(matches!(
            parse_response(
                "<methodResponse><fault><value><string>no</string></value></fault></methodResponse>"
            ),
            Err(XmlRpcError::Fault(_))
        ));
        assert!(parse_response("<html>not xml-rpc</html>").is_err());
    }
}
