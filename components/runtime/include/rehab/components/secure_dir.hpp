// The layout of a rig's key directory (`rehab keys init DIR`, docs/DEPLOYMENT.md "Secure rig"): the one
// place that names its files, used by `rehab keys` to write and check them and by the participants to
// load them.
//
//   const rehab::components::SecureFiles f = rehab::components::secure_files("/etc/rehab/keys", "mapper");
//   f.certificate;  // /etc/rehab/keys/identities/mapper/cert.pem
//
//   DIR/identity_ca.pem                 identity CA certificate: signs the identity certificates
//   DIR/permissions_ca.pem              permissions CA certificate: signs governance and permissions
//   DIR/governance.xml, governance.p7s  the domain governance, and the same signed (S/MIME)
//   DIR/identities/NAME/cert.pem        NAME's identity certificate (subject CN=NAME)
//   DIR/identities/NAME/key.pem         its private key (mode 0600)
//   DIR/identities/NAME/permissions.xml, permissions.p7s   NAME's permissions, and the same signed
//   DIR/private/identity_ca.key.pem, permissions_ca.key.pem   the CA keys (mode 0600): never copied to the
//   rig
//
// Two CAs, not one: Fast DDS accepts a signed document whose signer chains to the permissions CA, so with a
// single CA every identity's own key could sign permissions for itself.
#pragma once

#include <string>

namespace rehab::components {

struct SecureFiles {
  std::string identity_ca;
  std::string permissions_ca;
  std::string governance;  // signed
  std::string certificate;
  std::string private_key;
  std::string permissions;  // signed
};

inline std::string identity_dir(const std::string& dir, const std::string& identity) {
  return dir + "/identities/" + identity;
}

inline SecureFiles secure_files(const std::string& dir, const std::string& identity) {
  const std::string id = identity_dir(dir, identity);
  return {dir + "/identity_ca.pem", dir + "/permissions_ca.pem", dir + "/governance.p7s", id + "/cert.pem",
          id + "/key.pem",          id + "/permissions.p7s"};
}

}  // namespace rehab::components
