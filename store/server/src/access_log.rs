//! The access log's writer: pulls are committed in groups — one transaction for the pulls that
//! arrive while the previous group is being written — and each pull is answered only once its
//! entry is durable, so a busy store pays one commit (one fsync on SQLite) per group instead of
//! one per pull, and no answered pull is missing from the producer's log.

use tokio::sync::{mpsc, oneshot};

use crate::db::{Db, DbError};
use crate::repo::Pull;

/// The most pulls one transaction writes.
const MAX_GROUP: usize = 256;

type Request = (Pull, oneshot::Sender<Result<(), String>>);

/// A handle to the writer task.
pub struct AccessLogWriter {
    sender: mpsc::Sender<Request>,
}

impl AccessLogWriter {
    /// Starts the writer on the current tokio runtime.
    pub fn start(db: Db) -> Self {
        let (sender, receiver) = mpsc::channel(4 * MAX_GROUP);
        tokio::spawn(write_groups(db, receiver));
        Self { sender }
    }

    /// Writes `pull` to the log; returns once it is committed.
    pub async fn write(&self, pull: Pull) -> Result<(), DbError> {
        let (done, committed) = oneshot::channel();
        let stopped = || DbError::Corrupt { what: "access log", message: "the writer stopped".to_owned() };
        self.sender.send((pull, done)).await.map_err(|_| stopped())?;
        committed.await.map_err(|_| stopped())?.map_err(|message| DbError::Corrupt { what: "access log", message })
    }
}

async fn write_groups(db: Db, mut receiver: mpsc::Receiver<Request>) {
    let mut group: Vec<Request> = Vec::with_capacity(MAX_GROUP);
    while receiver.recv_many(&mut group, MAX_GROUP).await > 0 {
        let pulls: Vec<Pull> = group.iter().map(|(pull, _)| pull.clone()).collect();
        let result = db.log_accesses(&pulls).await.map_err(|error| error.to_string());
        for (_, done) in group.drain(..) {
            let _ = done.send(result.clone());
        }
    }
}
