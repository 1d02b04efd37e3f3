// DDS-Security on a participant (docs/DEPLOYMENT.md "Secure rig"): the builtin plugins of Fast DDS 2.9 —
// authentication builtin.PKI-DH, access control builtin.Access-Permissions, cryptography builtin.AES-GCM-GMAC
// — with the files of a key directory (rehab/components/secure_dir.hpp) as file:// URIs.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "rehab/components/dds.hpp"
#include "rehab/components/secure_dir.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {

namespace {

// Fast DDS opens the files itself and then says only that a plugin failed: each one is checked here first.
std::string file_uri(const std::string& path, const std::string& what, const ParticipantSettings& s) {
  if (::access(path.c_str(), R_OK) != 0)
    throw InputError("DDS-Security: " + what + " " + path + " cannot be read (" + std::strerror(errno) +
                     "); identity '" + s.identity + "' with keys " + s.secure_dir + " (rehab keys issue " +
                     s.secure_dir + " " + s.identity + " makes it)");
  return "file://" + std::filesystem::absolute(path).lexically_normal().string();
}

}  // namespace

void apply_security(const ParticipantSettings& settings, eprosima::fastdds::dds::DomainParticipantQos& qos) {
  if (settings.secure_dir.empty()) return;
  if (settings.identity.empty())
    throw InputError("DDS-Security: keys " + settings.secure_dir + " given without an identity");
  const SecureFiles f = secure_files(settings.secure_dir, settings.identity);
  const std::string identity_ca = file_uri(f.identity_ca, "the identity CA certificate", settings);
  const std::string permissions_ca = file_uri(f.permissions_ca, "the permissions CA certificate", settings);
  const std::string governance = file_uri(f.governance, "the signed governance", settings);
  const std::string certificate = file_uri(f.certificate, "the identity certificate", settings);
  const std::string private_key = file_uri(f.private_key, "the private key", settings);
  const std::string permissions = file_uri(f.permissions, "the signed permissions", settings);
  auto& props = qos.properties().properties();
  auto set = [&](const std::string& name, const std::string& value) { props.emplace_back(name, value); };
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set("dds.sec.auth.builtin.PKI-DH.identity_ca", identity_ca);
  set("dds.sec.auth.builtin.PKI-DH.identity_certificate", certificate);
  set("dds.sec.auth.builtin.PKI-DH.private_key", private_key);
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set("dds.sec.access.builtin.Access-Permissions.permissions_ca", permissions_ca);
  set("dds.sec.access.builtin.Access-Permissions.governance", governance);
  set("dds.sec.access.builtin.Access-Permissions.permissions", permissions);
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

namespace detail {

std::string participant_refused(const ParticipantSettings& s, const std::string& participant) {
  return "DDS-Security refused the " + participant + " as identity '" + s.identity + "' (keys " +
         s.secure_dir +
         "): Fast DDS did not accept its certificate, key, permissions or the governance (expired or not yet "
         "valid, not issued by this rig's CAs, permissions not for this certificate; Fast DDS logs the "
         "reason "
         "above). Run: rehab keys check " +
         s.secure_dir;
}

std::string endpoint_refused(const ParticipantSettings& s, const std::string& endpoint) {
  return "DDS-Security refused a " + endpoint + " to identity '" + s.identity + "': its permissions (" +
         secure_files(s.secure_dir, s.identity).permissions +
         ") do not allow it (the rig's access table, docs/DEPLOYMENT.md)";
}

}  // namespace detail

}  // namespace rehab::components
