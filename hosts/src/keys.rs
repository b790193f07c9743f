//! The key space, in one place. Under the configured prefix:
//!
//! | key                                   | what                                   |
//! |---------------------------------------|----------------------------------------|
//! | `P/alive/ROLE/INSTANCE/DIGEST`        | liveliness token: a host holds ROLE    |
//! | `P/manifest/ROLE`                     | queryable: that host's full manifest   |
//! | `P/board/KEY`                         | board updates; queryable: latest value |
//! | `P/mail/ROLE/PROCESS`                 | posts (put) and requests (get)         |
//! | `P/stream/KEY`                        | stream messages, every one delivered   |
//!
//! The manifest digest rides in the liveliness key, so a host learns whether
//! a newcomer agrees with it from the token alone and fetches the manifest
//! only to name the differing file.

#![cfg_attr(not(feature = "zenoh"), allow(dead_code))]

use crate::error::HostError;

/// The keys of one deployment.
#[derive(Clone, Debug)]
pub(crate) struct Keys {
    prefix: String,
}

/// A host as its liveliness key describes it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Peer {
    pub role: String,
    /// Sortable: start time in nanoseconds since the epoch, then the pid.
    /// Of two hosts claiming one role, the earlier keeps it.
    pub instance: String,
    /// [`crate::Manifest::digest`] of the host's manifest.
    pub digest: String,
}

impl Keys {
    pub fn new(prefix: &str) -> Self {
        Keys {
            prefix: prefix.to_string(),
        }
    }

    pub fn alive(&self, peer: &Peer) -> String {
        format!(
            "{}/alive/{}/{}/{}",
            self.prefix, peer.role, peer.instance, peer.digest
        )
    }

    pub fn alive_all(&self) -> String {
        format!("{}/alive/**", self.prefix)
    }

    /// The peer a liveliness key names, if it is one of ours.
    pub fn parse_alive(&self, key: &str) -> Option<Peer> {
        let rest = key.strip_prefix(&self.prefix)?.strip_prefix("/alive/")?;
        let mut chunks = rest.split('/');
        let (role, instance, digest) = (chunks.next()?, chunks.next()?, chunks.next()?);
        chunks.next().is_none().then(|| Peer {
            role: role.to_string(),
            instance: instance.to_string(),
            digest: digest.to_string(),
        })
    }

    pub fn manifest(&self, role: &str) -> String {
        format!("{}/manifest/{role}", self.prefix)
    }

    pub fn board(&self, key: &str) -> String {
        format!("{}/board/{key}", self.prefix)
    }

    pub fn stream(&self, key: &str) -> String {
        format!("{}/stream/{key}", self.prefix)
    }

    pub fn mail(&self, role: &str, process: &str) -> String {
        format!("{}/mail/{role}/{process}", self.prefix)
    }

    /// The process a mail key of `role` names.
    pub fn parse_mail<'k>(&self, role: &str, key: &'k str) -> Option<&'k str> {
        key.strip_prefix(&self.prefix)?
            .strip_prefix("/mail/")?
            .strip_prefix(role)?
            .strip_prefix('/')
    }
}

/// A board key: chunks of ASCII letters, digits, `-` and `_`, joined by `/`.
pub(crate) fn check_board_key(key: &str) -> Result<(), HostError> {
    let ok = key.split('/').all(|chunk| {
        !chunk.is_empty()
            && chunk
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
    });
    if ok {
        Ok(())
    } else {
        Err(HostError::BadName {
            what: "board key",
            name: key.to_string(),
        })
    }
}

/// A process name: one key chunk.
pub(crate) fn check_process(name: &str) -> Result<(), HostError> {
    if !name.contains('/') {
        check_board_key(name).map_err(|_| HostError::BadName {
            what: "process name",
            name: name.to_string(),
        })
    } else {
        Err(HostError::BadName {
            what: "process name",
            name: name.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn liveliness_keys_round_trip() {
        let keys = Keys::new("rig");
        let peer = Peer {
            role: "vision".into(),
            instance: "00000000000000000001-42".into(),
            digest: "abcdef0123456789".into(),
        };
        let key = keys.alive(&peer);
        assert_eq!(
            key,
            "rig/alive/vision/00000000000000000001-42/abcdef0123456789"
        );
        assert_eq!(keys.parse_alive(&key), Some(peer));
        assert_eq!(keys.parse_alive("rig/alive/vision"), None);
        assert_eq!(keys.parse_alive("other/alive/a/b/c"), None);
    }

    #[test]
    fn mail_keys_name_the_process() {
        let keys = Keys::new("rig");
        let key = keys.mail("view", "view");
        assert_eq!(keys.parse_mail("view", &key), Some("view"));
        assert_eq!(keys.parse_mail("teleop", &key), None);
    }

    #[test]
    fn bad_names_are_refused() {
        check_board_key("tracker/pose").unwrap();
        assert!(check_board_key("tracker/*").is_err());
        assert!(check_board_key("a//b").is_err());
        check_process("teleop").unwrap();
        assert!(check_process("a/b").is_err());
    }
}
