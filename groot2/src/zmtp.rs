//! ZMTP 3.0, the ZeroMQ wire protocol (rfc.zeromq.org/spec/23), as far as the Groot2 protocol
//! uses it: TCP, the NULL security mechanism, and REQ, REP, PUB and SUB peers of libzmq 4.
//!
//! It is written here rather than taken from a crate so that what a peer announces is bounded
//! *before* it is allocated: a frame header may claim 2⁶⁴ bytes, and a monitor that connects to
//! processes on a plant network must refuse that instead of reserving it. Every read of a
//! [`Connection`] checks the message against its [`FrameLimits`] first.
//!
//! A connection exchanges the 64-byte greeting (we announce 3.0, which libzmq 4 accepts and
//! answers in kind: subscriptions then travel as messages, not 3.1's SUBSCRIBE commands), then
//! READY commands carrying each side's socket type, then messages: each a run of frames with
//! the MORE flag on all but the last.

use std::io;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// The socket types this module speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SocketType {
    /// Sends a request, then waits for its reply.
    Req,
    /// Answers requests.
    Rep,
    /// Sends messages to every subscriber.
    Pub,
    /// Receives the messages it subscribed to.
    Sub,
}

impl SocketType {
    fn name(self) -> &'static str {
        match self {
            Self::Req => "REQ",
            Self::Rep => "REP",
            Self::Pub => "PUB",
            Self::Sub => "SUB",
        }
    }

    /// The peer types ZMTP lets this type talk to.
    fn accepts(self, peer: &str) -> bool {
        match self {
            Self::Req => matches!(peer, "REP" | "ROUTER"),
            Self::Rep => matches!(peer, "REQ" | "DEALER"),
            Self::Pub => matches!(peer, "SUB" | "XSUB"),
            Self::Sub => matches!(peer, "PUB" | "XPUB"),
        }
    }
}

/// The most a peer may send in one message; checked before anything is allocated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameLimits {
    /// Bytes of all frames of one message together.
    pub max_message_bytes: usize,
    /// Frames in one message.
    pub max_frames: usize,
}

impl Default for FrameLimits {
    /// 16 MiB and 16 frames: room for the XML of a tree of 65,535 nodes (uids are 16 bits).
    fn default() -> Self {
        Self { max_message_bytes: 16 << 20, max_frames: 16 }
    }
}

/// Why a ZMTP exchange failed.
#[derive(Debug, thiserror::Error)]
pub enum ZmtpError {
    /// The TCP connection failed or closed.
    #[error("{0}")]
    Io(#[from] io::Error),
    /// The peer broke the protocol.
    #[error("the peer broke the ZeroMQ protocol: {0}")]
    Protocol(String),
    /// The peer sent more than the limits allow.
    #[error("the peer sent {what}, more than the limit of {limit}")]
    TooLarge {
        /// What was too large.
        what: &'static str,
        /// The limit.
        limit: usize,
    },
}

const FLAG_MORE: u8 = 0b001;
const FLAG_LONG: u8 = 0b010;
const FLAG_COMMAND: u8 = 0b100;
/// The most a command (READY, PING, …) may hold; they carry a few properties.
const MAX_COMMAND_BYTES: usize = 64 << 10;

/// One ZMTP connection after its handshake.
#[derive(Debug)]
pub struct Connection {
    stream: TcpStream,
    limits: FrameLimits,
    /// The peer's socket type, from its READY command.
    peer_type: String,
}

impl Connection {
    /// Runs the handshake as `socket_type` over `stream` (either end of the TCP connection).
    pub async fn handshake(mut stream: TcpStream, socket_type: SocketType, limits: FrameLimits) -> Result<Self, ZmtpError> {
        stream.set_nodelay(true)?;
        stream.write_all(&greeting()).await?;
        let mut peer = [0_u8; 64];
        stream.read_exact(&mut peer[..11]).await?;
        if peer[0] != 0xff || peer[9] & 1 != 1 {
            return Err(ZmtpError::Protocol("the greeting does not start with ZeroMQ's signature".to_owned()));
        }
        if peer[10] < 3 {
            return Err(ZmtpError::Protocol(format!("the peer speaks ZMTP {}; expected 3 (ZeroMQ 4)", peer[10])));
        }
        stream.read_exact(&mut peer[11..]).await?;
        let mechanism = peer[12..32].split(|&byte| byte == 0).next().unwrap_or_default();
        if mechanism != b"NULL" {
            let mechanism = String::from_utf8_lossy(mechanism);
            return Err(ZmtpError::Protocol(format!("the peer asks for the {mechanism} security mechanism; only NULL is supported")));
        }
        let mut connection = Self { stream, limits, peer_type: String::new() };
        connection.send_command(b"READY", &property("Socket-Type", socket_type.name().as_bytes())).await?;
        let (name, body) = connection.read_command().await?;
        match name.as_slice() {
            b"READY" => {}
            b"ERROR" => return Err(ZmtpError::Protocol(format!("the peer refused: {}", error_reason(&body)))),
            other => return Err(ZmtpError::Protocol(format!("expected READY, got the command {}", String::from_utf8_lossy(other)))),
        }
        let peer_type = properties(&body)?
            .into_iter()
            .find(|(key, _)| key.eq_ignore_ascii_case("Socket-Type"))
            .map(|(_, value)| String::from_utf8_lossy(&value).into_owned())
            .ok_or_else(|| ZmtpError::Protocol("READY does not say the peer's socket type".to_owned()))?;
        if !socket_type.accepts(&peer_type) {
            return Err(ZmtpError::Protocol(format!("a {} socket cannot talk to a {peer_type} socket", socket_type.name())));
        }
        connection.peer_type = peer_type;
        Ok(connection)
    }

    /// Connects to `address` as `socket_type`.
    pub async fn connect(address: std::net::SocketAddr, socket_type: SocketType, limits: FrameLimits) -> Result<Self, ZmtpError> {
        let stream = TcpStream::connect(address).await?;
        Self::handshake(stream, socket_type, limits).await
    }

    /// The peer's socket type (`REP`, `SUB`, …).
    pub fn peer_type(&self) -> &str {
        &self.peer_type
    }

    /// Sends one message of `frames`.
    pub async fn send(&mut self, frames: &[&[u8]]) -> Result<(), ZmtpError> {
        let mut buffer = Vec::with_capacity(frames.iter().map(|frame| frame.len() + 9).sum());
        for (index, frame) in frames.iter().enumerate() {
            let more = if index + 1 < frames.len() { FLAG_MORE } else { 0 };
            push_frame(&mut buffer, more, frame);
        }
        self.stream.write_all(&buffer).await?;
        Ok(())
    }

    /// Receives the next message (answering PINGs and skipping other commands on the way).
    pub async fn receive(&mut self) -> Result<Vec<Vec<u8>>, ZmtpError> {
        let mut frames = Vec::new();
        let mut total = 0_usize;
        loop {
            let (flags, length) = self.read_frame_header().await?;
            if flags & FLAG_COMMAND != 0 {
                let body = self.read_body(length, MAX_COMMAND_BYTES, "a command").await?;
                let (name, data) = split_command(&body)?;
                if name == b"PING" {
                    // PONG echoes the ping's context (after its 2-byte TTL).
                    self.send_command(b"PONG", data.get(2..).unwrap_or_default()).await?;
                } else if name == b"ERROR" {
                    return Err(ZmtpError::Protocol(format!("the peer closed with an error: {}", error_reason(data))));
                }
                continue;
            }
            if frames.len() == self.limits.max_frames {
                return Err(ZmtpError::TooLarge { what: "a message with more frames", limit: self.limits.max_frames });
            }
            total = total.saturating_add(length);
            if total > self.limits.max_message_bytes {
                return Err(ZmtpError::TooLarge { what: "a larger message (bytes)", limit: self.limits.max_message_bytes });
            }
            frames.push(self.read_body(length, self.limits.max_message_bytes, "a frame").await?);
            if flags & FLAG_MORE == 0 {
                return Ok(frames);
            }
        }
    }

    async fn read_frame_header(&mut self) -> Result<(u8, usize), ZmtpError> {
        let flags = self.stream.read_u8().await?;
        if flags & !(FLAG_MORE | FLAG_LONG | FLAG_COMMAND) != 0 {
            return Err(ZmtpError::Protocol(format!("frame flags {flags:#04x}")));
        }
        let length = if flags & FLAG_LONG != 0 {
            let length = self.stream.read_u64().await?;
            usize::try_from(length).unwrap_or(usize::MAX)
        } else {
            usize::from(self.stream.read_u8().await?)
        };
        Ok((flags, length))
    }

    async fn read_body(&mut self, length: usize, limit: usize, what: &'static str) -> Result<Vec<u8>, ZmtpError> {
        if length > limit {
            return Err(ZmtpError::TooLarge { what, limit });
        }
        let mut body = vec![0; length];
        self.stream.read_exact(&mut body).await?;
        Ok(body)
    }

    async fn read_command(&mut self) -> Result<(Vec<u8>, Vec<u8>), ZmtpError> {
        let (flags, length) = self.read_frame_header().await?;
        if flags & FLAG_COMMAND == 0 {
            return Err(ZmtpError::Protocol("expected a command during the handshake".to_owned()));
        }
        let body = self.read_body(length, MAX_COMMAND_BYTES, "a command").await?;
        let (name, data) = split_command(&body)?;
        Ok((name.to_vec(), data.to_vec()))
    }

    async fn send_command(&mut self, name: &[u8], data: &[u8]) -> Result<(), ZmtpError> {
        let mut body = Vec::with_capacity(1 + name.len() + data.len());
        body.push(u8::try_from(name.len()).unwrap_or(u8::MAX));
        body.extend_from_slice(name);
        body.extend_from_slice(data);
        let mut buffer = Vec::with_capacity(body.len() + 9);
        push_frame(&mut buffer, FLAG_COMMAND, &body);
        self.stream.write_all(&buffer).await?;
        Ok(())
    }
}

/// Our greeting: signature, version 3.0, mechanism NULL, not a server.
fn greeting() -> [u8; 64] {
    let mut greeting = [0_u8; 64];
    greeting[0] = 0xff;
    greeting[9] = 0x7f;
    greeting[10] = 3;
    greeting[12..16].copy_from_slice(b"NULL");
    greeting
}

fn push_frame(buffer: &mut Vec<u8>, flags: u8, body: &[u8]) {
    if let Ok(short) = u8::try_from(body.len()) {
        buffer.push(flags);
        buffer.push(short);
    } else {
        buffer.push(flags | FLAG_LONG);
        buffer.extend_from_slice(&(body.len() as u64).to_be_bytes());
    }
    buffer.extend_from_slice(body);
}

fn split_command(body: &[u8]) -> Result<(&[u8], &[u8]), ZmtpError> {
    let length = usize::from(*body.first().ok_or_else(|| ZmtpError::Protocol("an empty command".to_owned()))?);
    let name = body.get(1..=length).ok_or_else(|| ZmtpError::Protocol("a command name longer than the command".to_owned()))?;
    Ok((name, &body[1 + length..]))
}

/// A READY property: name length (1 byte), name, value length (4 bytes), value.
fn property(name: &str, value: &[u8]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(5 + name.len() + value.len());
    bytes.push(u8::try_from(name.len()).unwrap_or(u8::MAX));
    bytes.extend_from_slice(name.as_bytes());
    bytes.extend_from_slice(&u32::try_from(value.len()).unwrap_or(u32::MAX).to_be_bytes());
    bytes.extend_from_slice(value);
    bytes
}

fn properties(mut data: &[u8]) -> Result<Vec<(String, Vec<u8>)>, ZmtpError> {
    let broken = || ZmtpError::Protocol("a READY property runs past the command".to_owned());
    let mut properties = Vec::new();
    while let Some((&name_length, rest)) = data.split_first() {
        let name = rest.get(..usize::from(name_length)).ok_or_else(broken)?;
        let rest = &rest[name.len()..];
        let length = rest.get(..4).ok_or_else(broken)?;
        let length = usize::try_from(u32::from_be_bytes([length[0], length[1], length[2], length[3]])).map_err(|_| broken())?;
        let value = rest.get(4..4 + length).ok_or_else(broken)?;
        properties.push((String::from_utf8_lossy(name).into_owned(), value.to_vec()));
        data = &rest[4 + length..];
    }
    Ok(properties)
}

fn error_reason(data: &[u8]) -> String {
    let length = data.first().map_or(0, |&length| usize::from(length));
    String::from_utf8_lossy(data.get(1..=length).unwrap_or_default()).into_owned()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use tokio::net::TcpListener;

    async fn pair(server: SocketType, client: SocketType, limits: FrameLimits) -> (Connection, Connection) {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let address = listener.local_addr().unwrap();
        let accept = tokio::spawn(async move {
            let (stream, _) = listener.accept().await.unwrap();
            Connection::handshake(stream, server, limits).await.unwrap()
        });
        let client = Connection::connect(address, client, limits).await.unwrap();
        (accept.await.unwrap(), client)
    }

    #[tokio::test]
    async fn messages_of_short_and_long_frames_arrive_whole() {
        let (mut server, mut client) = pair(SocketType::Rep, SocketType::Req, FrameLimits::default()).await;
        assert_eq!((server.peer_type(), client.peer_type()), ("REQ", "REP"));
        let long = vec![7_u8; 300];
        client.send(&[b"", b"header", &long]).await.unwrap();
        assert_eq!(server.receive().await.unwrap(), [b"".to_vec(), b"header".to_vec(), long]);
    }

    #[tokio::test]
    async fn what_a_peer_announces_is_refused_before_it_is_read() {
        let limits = FrameLimits { max_message_bytes: 100, max_frames: 3 };
        let (mut server, mut client) = pair(SocketType::Rep, SocketType::Req, limits).await;
        client.send(&[&[0; 101]]).await.unwrap();
        assert!(matches!(server.receive().await, Err(ZmtpError::TooLarge { limit: 100, .. })));
        let (mut server, mut client) = pair(SocketType::Rep, SocketType::Req, limits).await;
        client.send(&[b"a", b"b", b"c", b"d"]).await.unwrap();
        assert!(matches!(server.receive().await, Err(ZmtpError::TooLarge { limit: 3, .. })));
        // A frame header claiming 2^63 bytes: refused, nothing reserved.
        let (mut server, client) = pair(SocketType::Rep, SocketType::Req, limits).await;
        let mut stream = client.stream;
        stream.write_all(&[FLAG_LONG, 0x80, 0, 0, 0, 0, 0, 0, 0]).await.unwrap();
        assert!(matches!(server.receive().await, Err(ZmtpError::TooLarge { .. })));
    }

    #[tokio::test]
    async fn mismatched_sockets_and_foreign_greetings_are_refused() {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let address = listener.local_addr().unwrap();
        let server = tokio::spawn(async move {
            let (stream, _) = listener.accept().await.unwrap();
            Connection::handshake(stream, SocketType::Pub, FrameLimits::default()).await
        });
        let client = Connection::connect(address, SocketType::Req, FrameLimits::default()).await;
        assert!(client.unwrap_err().to_string().contains("cannot talk to a PUB socket"));
        assert!(server.await.unwrap().is_err());

        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let address = listener.local_addr().unwrap();
        tokio::spawn(async move {
            let (mut stream, _) = listener.accept().await.unwrap();
            stream.write_all(b"HTTP/1.1 400 Bad Request\r\n\r\n").await.unwrap();
        });
        let error = Connection::connect(address, SocketType::Req, FrameLimits::default()).await.unwrap_err();
        assert!(error.to_string().contains("ZeroMQ's signature"), "{error}");
    }
}
