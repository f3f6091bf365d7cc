//! *Attach to a running tree…*: the studio, served by `umbra serve`, watches a running
//! BehaviorTree.CPP process through the server (which connects to the process's Groot2
//! publisher, for hosts on its allow-list only). The process's tree becomes the document and
//! its transitions arrive on the Run tab's timeline as they happen; one update request is in
//! flight at a time, each answered as soon as something new happens (or after a second).

use egui::Context;

use super::{BottomTab, StudioApp};
use crate::actions::Action;
use crate::monitor::MonitorSession;
use crate::remote::Event;

/// The attach dialog's state.
#[derive(Default)]
pub struct AttachUi {
    /// The dialog, when open: the address typed in, and `true` while the server attaches.
    pub dialog: Option<(String, bool)>,
    /// Why the last attach was refused.
    pub refused: Option<String>,
    /// The monitor whose first update (with the tree) is awaited: id and address.
    pending: Option<(String, String)>,
    /// An address to attach to once signed in (a `?attach=host:port` link).
    pub(super) link: Option<String>,
}

/// The address the dialog starts with: BT.CPP's default Groot2 port on this machine.
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:1667";

impl StudioApp {
    /// Attaches to `address` once the server has signed the studio in (a `?attach=host:port`
    /// link, e.g. from a robot's dashboard).
    pub fn attach_link(&mut self, address: &str) {
        self.panels.attach.link = Some(address.to_owned());
    }

    /// Asks the server to attach to `address`.
    pub(super) fn attach(&mut self, address: &str) {
        let Some(remote) = self.remote.as_mut() else {
            self.error("Attaching to a running tree needs `umbra serve`: the server connects to the process.");
            return;
        };
        remote.attach(address.trim());
        self.panels.attach.refused = None;
        if let Some((_, attaching)) = self.panels.attach.dialog.as_mut() {
            *attaching = true;
        }
    }

    /// Stops watching the live process (the tree and what arrived stay).
    pub(super) fn detach(&mut self) {
        if self.release_live() {
            self.info("Detached from the running tree; what arrived stays on the timeline.");
        }
    }

    /// Tells the server this studio no longer watches its live process (so its hooks are
    /// removed and the monitor stops); `true` if there was one to leave.
    pub(super) fn release_live(&mut self) -> bool {
        use umbra_engine::format::monitored::MonitorPhase;
        let live = self.monitor.as_mut().and_then(|monitor| monitor.live.as_mut());
        let Some(live) = live.filter(|live| matches!(live.phase, MonitorPhase::Attaching | MonitorPhase::Attached)) else { return false };
        if let Some(remote) = self.remote.as_mut() {
            remote.detach(&live.id);
        }
        live.phase = MonitorPhase::Stopped;
        true
    }

    /// Sends a hook command for the live process (through the server).
    pub(super) fn monitor_command(&mut self, send: impl FnOnce(&mut crate::remote::Remote, &str)) {
        let id = self.monitor.as_ref().and_then(|monitor| monitor.live.as_ref()).map(|live| live.id.clone());
        match (id, self.remote.as_mut()) {
            (Some(id), Some(remote)) => send(remote, &id),
            _ => self.error("Breakpoints and status injection act on a process watched live (Attach to a running tree…)."),
        }
    }

    /// Handles the monitor events of the server; `false` for other events.
    pub(super) fn on_monitor_event(&mut self, event: &Event) -> bool {
        match event {
            Event::Attached { id, address } => {
                self.panels.attach.pending = Some((id.clone(), address.clone()));
                self.panels.attach.dialog = None;
                self.info(format!("Attached to {address}; downloading its tree."));
                if let Some(remote) = self.remote.as_mut() {
                    remote.monitor_updates(id, 0, true);
                }
            }
            Event::AttachRefused(detail) => {
                self.error(format!("Cannot attach: {detail}"));
                self.panels.attach.refused = Some(detail.clone());
                if let Some((_, attaching)) = self.panels.attach.dialog.as_mut() {
                    *attaching = false;
                }
            }
            Event::MonitorUpdate { id, update } => self.on_monitor_update(id, update),
            Event::MonitorCommandRefused(detail) => self.error(format!("The process refused: {detail}")),
            Event::MonitorFailed { id, detail } => {
                let ours = self.monitor.as_ref().and_then(|monitor| monitor.live.as_ref()).is_some_and(|live| live.id == *id);
                // The server may still watch the process: leave it, so its hooks go.
                if ours
                    && self.release_live()
                    && let Some(live) = self.monitor.as_mut().and_then(|monitor| monitor.live.as_mut())
                {
                    live.phase = umbra_engine::format::monitored::MonitorPhase::Lost;
                    live.error = Some(detail.clone());
                }
                self.error(format!("Lost the running tree: {detail}"));
            }
            _ => return false,
        }
        true
    }

    fn on_monitor_update(&mut self, id: &str, update: &umbra_engine::format::monitored::MonitorUpdate) {
        use umbra_engine::format::monitored::MonitorPhase;
        let pending = self.panels.attach.pending.clone().filter(|(pending, _)| pending == id);
        if let (Some((_, address)), Some(xml)) = (pending, &update.tree_xml) {
            self.panels.attach.pending = None;
            match umbra_engine::format::monitored::read_monitored_tree(xml, &self.limits) {
                Ok(tree) => {
                    let nodes = tree.nodes.len();
                    let monitor = MonitorSession::live(id, &address, update, tree);
                    self.editor.replace_document(monitor.document().clone(), None, umbra_engine::format::TreeFormat::BtCppXml, false);
                    self.sources.import_warnings.clear();
                    self.after_document_replaced();
                    self.monitor = Some(monitor);
                    self.view.bottom_tab = BottomTab::Run;
                    self.tell(format!("Watching the tree of {address} live: {nodes} nodes."), false);
                }
                Err(error) => {
                    self.error(format!("The tree {address} sent cannot be read: {error}"));
                    if let Some(remote) = self.remote.as_mut() {
                        remote.detach(id);
                    }
                    return;
                }
            }
        } else if let Some(monitor) = self.monitor.as_mut().filter(|monitor| monitor.live.as_ref().is_some_and(|live| live.id == id)) {
            monitor.apply(update);
            if let Some(error) = update.error.as_ref().filter(|_| update.phase == MonitorPhase::Lost) {
                let message = format!("Lost the running tree: {error} ({} transitions received)", monitor.len());
                self.tell(message, true);
            }
        } else if self.panels.attach.pending.as_ref().is_some_and(|(pending, _)| pending == id) {
            if update.phase == MonitorPhase::Lost {
                self.panels.attach.pending = None;
                let error = update.error.clone().unwrap_or_default();
                self.tell(format!("Cannot attach to {}: {error}", update.address), true);
                return;
            }
            // Still connecting: ask again.
        } else {
            return;
        }
        let waiting_for_tree = self.panels.attach.pending.as_ref().is_some_and(|(pending, _)| pending == id);
        let live = self.monitor.as_ref().and_then(|monitor| monitor.live.as_ref()).filter(|live| live.id == id);
        let next = live.map_or(0, |live| live.received);
        let over = matches!(update.phase, MonitorPhase::Lost | MonitorPhase::Stopped)
            || live.is_some_and(|live| live.phase == MonitorPhase::Stopped);
        if !over && let Some(remote) = self.remote.as_mut() {
            remote.monitor_updates(id, next, waiting_for_tree);
        }
    }

    /// Logs `message` (a warning if `warning`); in the browser also on the console (the
    /// end-to-end test waits for it).
    fn tell(&mut self, message: String, warning: bool) {
        #[cfg(target_arch = "wasm32")]
        web_sys::console::info_1(&message.clone().into());
        if warning { self.warning(message) } else { self.info(message) }
    }

    /// The attach dialog.
    pub(super) fn attach_dialog_ui(&mut self, ctx: &Context, actions: &mut Vec<Action>) {
        let Some((mut address, attaching)) = self.panels.attach.dialog.clone() else { return };
        let mut open = true;
        egui::Window::new("Attach to a running tree").open(&mut open).collapsible(false).resizable(false).show(ctx, |ui| {
            ui.label("The host:port of a BehaviorTree.CPP process that publishes its tree with Groot2Publisher (default port 1667).");
            ui.weak("The server connects to it, so the host must be on the server's allow-list (`umbra serve --monitor-allow`; loopback by default).");
            ui.horizontal(|ui| {
                ui.add(egui::TextEdit::singleline(&mut address).desired_width(220.0).id_salt("attach_address"));
                if ui.add_enabled(!attaching && !address.trim().is_empty(), egui::Button::new("◉ Attach")).clicked() {
                    actions.push(Action::Attach(address.clone()));
                }
                if attaching {
                    ui.spinner();
                }
            });
            if let Some(refused) = &self.panels.attach.refused {
                ui.colored_label(crate::visuals::ERROR_COLOR, refused);
            }
        });
        self.panels.attach.dialog = open.then_some((address, attaching));
    }
}
