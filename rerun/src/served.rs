//! A run served live (for `umbra serve`): its recording goes to a rerun gRPC server of its own,
//! on a loopback port, which keeps it in memory for a viewer that connects at any time — the
//! rerun web viewer the same process serves —, to an `.rrd` file as it is logged, and to a
//! [`RecordingSummary`] of what was logged (for checking a run without decoding its file).

use std::path::Path;
use std::sync::{Arc, Mutex};

use rerun::RecordingStream;
use umbra_cells::CellError;

use super::{RecordingSummary, builder_with_id, observer_error};

/// A recording stream that serves its run live and writes it to a file.
pub struct ServedRecording {
    /// The stream to hand to a [`super::RerunStreamer`].
    pub stream: RecordingStream,
    /// The gRPC server, shared by the stream's sinks and [`Self::close_file`].
    server: Arc<rerun::grpc_server::GrpcServerSink>,
    /// What a viewer connects to: `rerun+http://127.0.0.1:PORT/proxy`.
    pub grpc_url: String,
    /// The entities logged so far.
    pub summary: Arc<Mutex<RecordingSummary>>,
}

/// Opens the recording `recording_id` of a run of `cell`: served on a free loopback port
/// (keeping at most `memory_limit_bytes` of history for late viewers) and written to `rrd`.
/// The gRPC server lives as long as the stream (and its clones).
pub fn open_served(cell: &str, recording_id: &str, rrd: &Path, memory_limit_bytes: u64) -> Result<ServedRecording, CellError> {
    let port = free_loopback_port().map_err(|error| observer_error("cannot find a free loopback port", error))?;
    let options =
        rerun::ServerOptions { memory_limit: rerun::MemoryLimit::from_bytes(memory_limit_bytes), ..rerun::ServerOptions::default() };
    let server =
        rerun::grpc_server::GrpcServerSink::new("127.0.0.1", port, options).map_err(|error| observer_error("cannot serve gRPC", error))?;
    let grpc_url = server.uri().to_string();
    let server = Arc::new(server);
    let file = rerun::sink::FileSink::new(rrd).map_err(|error| observer_error(&format!("cannot write {}", rrd.display()), error))?;
    // Opened buffered, so the builder's blueprint is forwarded to both sinks when they are set.
    let stream = builder_with_id(cell, recording_id).buffered().map_err(|error| observer_error("cannot open the recording", error))?;
    let summary = Arc::new(Mutex::new(RecordingSummary::default()));
    let summarised = Arc::clone(&summary);
    let summarise = rerun::sink::CallbackSink::new(move |messages| {
        if let Ok(mut summary) = summarised.lock() {
            for message in messages {
                summary.add(message);
            }
        }
    });
    let sinks: Vec<Box<dyn rerun::sink::LogSink>> = vec![Box::new(SharedServer(Arc::clone(&server))), Box::new(file), Box::new(summarise)];
    stream.set_sinks(sinks);
    Ok(ServedRecording { stream, server, grpc_url, summary })
}

impl ServedRecording {
    /// Ends the file (an `.rrd` is complete, footer and all, only once its sink is closed) and
    /// keeps serving the recording over gRPC for as long as the stream lives.
    pub fn close_file(&self) {
        // Nothing logged is lost: the swap flushes everything to the old sinks first.
        self.stream.set_sink(Box::new(SharedServer(Arc::clone(&self.server))));
        let _ = self.stream.flush_blocking();
    }
}

/// The run's gRPC server as a sink that several sinks in turn can hold.
struct SharedServer(Arc<rerun::grpc_server::GrpcServerSink>);

impl rerun::sink::LogSink for SharedServer {
    fn send(&self, message: rerun::log::LogMsg) {
        self.0.send(message);
    }

    fn flush_blocking(&self, timeout: std::time::Duration) -> Result<(), rerun::sink::SinkFlushError> {
        self.0.flush_blocking(timeout)
    }
}

/// A TCP port on 127.0.0.1 that is free right now (the gRPC server binds it on its own thread).
fn free_loopback_port() -> std::io::Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}
