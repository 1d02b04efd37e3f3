// A rig's keys for DDS-Security (`rehab keys init|issue|check`, docs/DEPLOYMENT.md "Secure rig"): two CAs
// (identity, permissions; EC P-256), the signed governance, and per identity an EC P-256 certificate, its key
// and its signed permissions from the access table (access_table.hpp). Written with OpenSSL's C API into the
// layout of rehab/components/secure_dir.hpp.
//
//   rehab::security::init_keys("keys", {});                       // CAs + governance
//   rehab::security::issue_identity("keys", "mapper", {});        // identities/mapper/...
//   const CheckReport r = rehab::security::check_keys("keys", std::time(nullptr));
//   for (const Finding& f : r.problems) std::cerr << f.file << ": " << f.problem << "\n";
//
// Bad input (an unknown identity, a time that does not parse, a directory that would be overwritten, a CA
// that cannot be read) is a rehab::InputError naming the file or option; nothing is overwritten.
#pragma once

#include <ctime>
#include <string>
#include <vector>

namespace rehab::security {

struct Validity {
  std::time_t not_before = 0;
  std::time_t not_after = 0;
};

// From now (less a minute, for clocks a little apart) for `days` days.
Validity validity_for_days(double days);

struct InitOptions {
  std::string rig_name = "rehab-rig";  // in the CA subjects: "CN=<rig_name> identity CA"
  Validity validity = validity_for_days(3650);
};
// Creates DIR (or uses an empty one): both CAs, their keys in DIR/private, the governance signed.
void init_keys(const std::string& dir, const InitOptions& options);

struct IssueOptions {
  std::string host;  // the computer it runs on, if given: the certificate's subjectAltName DNS name
  Validity validity = validity_for_days(365);
  bool force = false;  // replace an identity issued before
};
// Issues `identity` (a name of the access table): certificate (subject "CN=<identity>"), key (0600), and its
// permissions for that subject, valid as the certificate. Returns the files written.
std::vector<std::string> issue_identity(const std::string& dir, const std::string& identity,
                                        const IssueOptions& options);

struct Finding {
  std::string file;
  std::string problem;
};
struct CheckReport {
  std::vector<std::string> ok;    // "identities/mapper/cert.pem: CN=mapper, valid until ..."
  std::vector<Finding> problems;  // each one a reason the rig would refuse something
};
// Checks at time `now`: both CA certificates (self-signed CAs, in their validity), the CA keys where present
// (matching, mode 0600), the governance signed by the permissions CA, and every identity: certificate chained
// to the identity CA and valid, key matching and mode 0600, permissions signed by the permissions CA, their
// grant's subject the certificate's, their validity current, the identity in the access table.
CheckReport check_keys(const std::string& dir, std::time_t now);

// "2027-01-31", "2027-01-31T12:00:00" or with a trailing "Z": UTC. `what` names the option in the error.
std::time_t parse_utc_time(const std::string& text, const std::string& what);

// The subject of the certificate in `pem_file` in RFC 2253 form ("CN=mapper"); InputError if unreadable.
std::string certificate_subject(const std::string& pem_file);

}  // namespace rehab::security
