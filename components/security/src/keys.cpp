#include "rehab/security/keys.hpp"

#include <fcntl.h>
#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "rehab/components/secure_dir.hpp"
#include "rehab/core/error.hpp"
#include "rehab/security/access_table.hpp"

namespace rehab::security {

namespace fs = std::filesystem;
using rehab::components::identity_dir;
using rehab::components::secure_files;

namespace {

// ---- OpenSSL handles ------------------------------------------------------------------------------------

struct Free {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(X509_STORE* p) const { X509_STORE_free(p); }
  void operator()(X509_STORE_CTX* p) const { X509_STORE_CTX_free(p); }
  void operator()(BIO* p) const { BIO_free_all(p); }
  void operator()(PKCS7* p) const { PKCS7_free(p); }
  void operator()(BIGNUM* p) const { BN_free(p); }
  void operator()(ASN1_TIME* p) const { ASN1_TIME_free(p); }
  void operator()(X509_EXTENSION* p) const { X509_EXTENSION_free(p); }
};
template <class T>
using Ptr = std::unique_ptr<T, Free>;

// The reason OpenSSL gave last (its error queue), emptied.
std::string openssl_error() {
  std::string s;
  unsigned long e;
  while ((e = ERR_get_error()) != 0) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    s += (s.empty() ? "" : "; ") + std::string(buf);
  }
  return s.empty() ? "no reason given" : s;
}

[[noreturn]] void fail(const std::string& what) { throw InputError(what + " (" + openssl_error() + ")"); }

// ---- files ----------------------------------------------------------------------------------------------

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot be read (" + std::strerror(errno) + ")");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Written whole to a temporary file, then renamed: a file is either the old one or the new one.
void write_file(const std::string& path, const std::string& data, mode_t mode) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, mode);
  if (fd < 0) throw InputError(tmp + ": cannot be written (" + std::strerror(errno) + ")");
  bool ok = ::fchmod(fd, mode) == 0;
  std::size_t done = 0;
  while (ok && done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  ok = (::fsync(fd) == 0) && ok;
  ok = (::close(fd) == 0) && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot be written (" + why + ")");
  }
}

std::string bio_text(BIO* b) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(b, &data);
  return n > 0 ? std::string(data, static_cast<std::size_t>(n)) : std::string();
}

Ptr<BIO> memory_bio() {
  Ptr<BIO> b(BIO_new(BIO_s_mem()));
  if (!b) fail("out of memory");
  return b;
}

Ptr<BIO> text_bio(const std::string& text) {
  Ptr<BIO> b(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  if (!b) fail("out of memory");
  return b;
}

// ---- keys and certificates ------------------------------------------------------------------------------

Ptr<EVP_PKEY> new_p256_key() {
  Ptr<EVP_PKEY> key(EVP_EC_gen("P-256"));
  if (!key) fail("cannot make an EC P-256 key");
  return key;
}

std::string key_pem(EVP_PKEY* key) {
  Ptr<BIO> b = memory_bio();
  if (PEM_write_bio_PrivateKey(b.get(), key, nullptr, nullptr, 0, nullptr, nullptr) != 1)
    fail("cannot encode a private key");
  return bio_text(b.get());
}

std::string cert_pem(X509* cert) {
  Ptr<BIO> b = memory_bio();
  if (PEM_write_bio_X509(b.get(), cert) != 1) fail("cannot encode a certificate");
  return bio_text(b.get());
}

Ptr<X509> load_cert(const std::string& path) {
  const std::string pem = read_file(path);
  Ptr<BIO> b = text_bio(pem);
  Ptr<X509> cert(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(path + ": not a PEM certificate");
  return cert;
}

Ptr<EVP_PKEY> load_key(const std::string& path) {
  const std::string pem = read_file(path);
  Ptr<BIO> b = text_bio(pem);
  Ptr<EVP_PKEY> key(PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, nullptr));
  if (!key) fail(path + ": not a PEM private key");
  return key;
}

std::string subject_of(X509* cert) {
  Ptr<BIO> b = memory_bio();
  if (X509_NAME_print_ex(b.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253) < 0)
    fail("cannot print a certificate subject");
  return bio_text(b.get());
}

// "SHA-256 AB:CD:...": the same on every computer of one rig (compare them when components do not match).
std::string fingerprint(X509* cert) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (X509_digest(cert, EVP_sha256(), md, &n) != 1) fail("cannot digest a certificate");
  std::string s = "SHA-256 ";
  char hex[4];
  for (unsigned int i = 0; i < n; ++i) {
    std::snprintf(hex, sizeof hex, i + 1 < n ? "%02X:" : "%02X", md[i]);
    s += hex;
  }
  return s;
}

std::time_t asn1_to_time(const ASN1_TIME* t) {
  std::tm tm{};
  if (ASN1_TIME_to_tm(t, &tm) != 1) return 0;
  return timegm(&tm);
}

void add_extension(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  Ptr<X509_EXTENSION> ext(X509V3_EXT_conf_nid(nullptr, &ctx, nid, value));
  if (!ext || X509_add_ext(cert, ext.get(), -1) != 1) fail(std::string("cannot add extension ") + value);
}

struct CertSpec {
  std::string common_name;
  Validity validity;
  bool ca = false;
  std::string dns_name;  // subjectAltName, if any
};

// A certificate for `key` signed by `issuer_key` (self-signed when `issuer` is null), SHA-256.
Ptr<X509> make_cert(const CertSpec& spec, EVP_PKEY* key, X509* issuer, EVP_PKEY* issuer_key) {
  Ptr<X509> cert(X509_new());
  if (!cert) fail("out of memory");
  X509_set_version(cert.get(), 2);  // v3
  Ptr<BIGNUM> serial(BN_new());
  if (!serial || BN_rand(serial.get(), 127, BN_RAND_TOP_ANY, BN_RAND_BOTTOM_ANY) != 1 ||
      BN_to_ASN1_INTEGER(serial.get(), X509_get_serialNumber(cert.get())) == nullptr)
    fail("cannot make a serial number");
  Ptr<ASN1_TIME> from(ASN1_TIME_set(nullptr, spec.validity.not_before));
  Ptr<ASN1_TIME> until(ASN1_TIME_set(nullptr, spec.validity.not_after));
  if (!from || !until || X509_set1_notBefore(cert.get(), from.get()) != 1 ||
      X509_set1_notAfter(cert.get(), until.get()) != 1)
    fail("cannot set the validity");
  X509_NAME* name = X509_get_subject_name(cert.get());
  if (X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8,
                                 reinterpret_cast<const unsigned char*>(spec.common_name.c_str()), -1, -1,
                                 0) != 1)
    fail("cannot set the subject CN=" + spec.common_name);
  X509* signer = issuer != nullptr ? issuer : cert.get();
  if (X509_set_issuer_name(cert.get(), X509_get_subject_name(signer)) != 1 ||
      X509_set_pubkey(cert.get(), key) != 1)
    fail("cannot set issuer and key");
  add_extension(cert.get(), signer, NID_basic_constraints,
                spec.ca ? "critical,CA:TRUE" : "critical,CA:FALSE");
  add_extension(
      cert.get(), signer, NID_key_usage,
      spec.ca ? "critical,digitalSignature,keyCertSign,cRLSign" : "critical,digitalSignature,keyAgreement");
  add_extension(cert.get(), signer, NID_subject_key_identifier, "hash");
  if (issuer != nullptr) add_extension(cert.get(), signer, NID_authority_key_identifier, "keyid:always");
  if (!spec.dns_name.empty())
    add_extension(cert.get(), signer, NID_subject_alt_name, ("DNS:" + spec.dns_name).c_str());
  if (X509_sign(cert.get(), issuer_key != nullptr ? issuer_key : key, EVP_sha256()) == 0)
    fail("cannot sign the certificate CN=" + spec.common_name);
  return cert;
}

// `text` signed by `signer` as S/MIME (multipart/signed, detached, text/plain content): what Fast DDS's
// Access-Permissions reads (SMIME_read_PKCS7 + PKCS7_verify with PKCS7_TEXT).
std::string smime_sign(const std::string& text, X509* signer, EVP_PKEY* key) {
  const int flags = PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM;
  Ptr<BIO> in = text_bio(text);
  Ptr<PKCS7> p7(PKCS7_sign(signer, key, nullptr, in.get(), flags));
  if (!p7) fail("cannot sign");
  Ptr<BIO> again = text_bio(text);
  Ptr<BIO> out = memory_bio();
  if (SMIME_write_PKCS7(out.get(), p7.get(), again.get(), flags) != 1) fail("cannot write S/MIME");
  return bio_text(out.get());
}

Ptr<X509_STORE> store_of(X509* ca, std::time_t now) {
  Ptr<X509_STORE> store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca) != 1) fail("cannot make a certificate store");
  X509_VERIFY_PARAM_set_time(X509_STORE_get0_param(store.get()), now);
  return store;
}

// The signed content of an S/MIME file verified against `ca`, or the reason it is not.
struct Verified {
  bool ok = false;
  std::string content;
  std::string why;
};
Verified smime_verify(const std::string& path, X509* ca, std::time_t now) {
  Verified v;
  std::string text;
  try {
    text = read_file(path);
  } catch (const InputError&) {
    v.why = "cannot be read";
    return v;
  }
  Ptr<BIO> in = text_bio(text);
  BIO* content_raw = nullptr;
  Ptr<PKCS7> p7(SMIME_read_PKCS7(in.get(), &content_raw));
  Ptr<BIO> content(content_raw);
  if (!p7) {
    v.why = "not an S/MIME signed document (" + openssl_error() + ")";
    return v;
  }
  Ptr<X509_STORE> store = store_of(ca, now);
  Ptr<BIO> out = memory_bio();
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    v.why =
        "signature not valid for the permissions CA (tampered, or signed by another CA: " + openssl_error() +
        ")";
    return v;
  }
  v.ok = true;
  v.content = bio_text(out.get());
  return v;
}

// The text between <tag> and </tag>, empty if absent.
std::string element(const std::string& xml, const std::string& tag) {
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  const std::size_t a = xml.find(open);
  if (a == std::string::npos) return {};
  const std::size_t b = xml.find(close, a + open.size());
  if (b == std::string::npos) return {};
  return xml.substr(a + open.size(), b - a - open.size());
}

std::string file_mode_problem(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "cannot be read (" + std::string(std::strerror(errno)) + ")";
  if ((st.st_mode & 077) != 0) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return std::string("a private key readable by others (mode ") + buf + "; chmod 600 it)";
  }
  return {};
}

void make_private_dir(const std::string& path, mode_t mode) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) throw InputError(path + ": cannot be created (" + ec.message() + ")");
  if (::chmod(path.c_str(), mode) != 0)
    throw InputError(path + ": cannot set its mode (" + std::strerror(errno) + ")");
}

std::string ca_key_path(const std::string& dir, const char* which) {
  return dir + "/private/" + which + "_ca.key.pem";
}

void check_validity(const Validity& v, const std::string& what) {
  if (v.not_after <= v.not_before)
    throw InputError(what + ": not after (" + xml_time(v.not_after) + ") must be later than not before (" +
                     xml_time(v.not_before) + ")");
}

}  // namespace

Validity validity_for_days(double days) {
  const std::time_t now = std::time(nullptr);
  return {now - 60, now + static_cast<std::time_t>(days * 86400.0)};
}

std::time_t parse_utc_time(const std::string& text, const std::string& what) {
  std::tm tm{};
  std::string s = text;
  if (!s.empty() && (s.back() == 'Z' || s.back() == 'z')) s.pop_back();
  const char* end = nullptr;
  if (s.size() == 10)
    end = strptime(s.c_str(), "%Y-%m-%d", &tm);
  else
    end = strptime(s.c_str(), "%Y-%m-%dT%H:%M:%S", &tm);
  if (end == nullptr || *end != '\0')
    throw InputError(what + ": '" + text + "' is not a UTC time YYYY-MM-DD or YYYY-MM-DDTHH:MM:SS[Z]");
  return timegm(&tm);
}

std::string certificate_subject(const std::string& pem_file) {
  Ptr<X509> cert = load_cert(pem_file);
  return subject_of(cert.get());
}

void init_keys(const std::string& dir, const InitOptions& options) {
  check_validity(options.validity, "rehab keys init");
  const auto files = secure_files(dir, "");
  for (const std::string& f : {files.identity_ca, files.permissions_ca, files.governance})
    if (fs::exists(f)) throw InputError(f + ": exists already; a rig's CA is made once (nothing changed)");
  make_private_dir(dir, 0755);
  make_private_dir(dir + "/private", 0700);
  make_private_dir(dir + "/identities", 0755);
  Ptr<EVP_PKEY> id_key = new_p256_key();
  Ptr<EVP_PKEY> perm_key = new_p256_key();
  Ptr<X509> id_ca = make_cert({options.rig_name + " identity CA", options.validity, true, ""}, id_key.get(),
                              nullptr, nullptr);
  Ptr<X509> perm_ca = make_cert({options.rig_name + " permissions CA", options.validity, true, ""},
                                perm_key.get(), nullptr, nullptr);
  const std::string governance = governance_xml();
  write_file(ca_key_path(dir, "identity"), key_pem(id_key.get()), 0600);
  write_file(ca_key_path(dir, "permissions"), key_pem(perm_key.get()), 0600);
  write_file(files.identity_ca, cert_pem(id_ca.get()), 0644);
  write_file(files.permissions_ca, cert_pem(perm_ca.get()), 0644);
  write_file(dir + "/governance.xml", governance, 0644);
  write_file(files.governance, smime_sign(governance, perm_ca.get(), perm_key.get()), 0644);
}

std::vector<std::string> issue_identity(const std::string& dir, const std::string& identity,
                                        const IssueOptions& options) {
  const IdentityRule* rule = find_identity(identity);
  if (rule == nullptr)
    throw InputError("rehab keys issue: unknown identity '" + identity + "' (one of: " + identity_names() +
                     ")");
  check_validity(options.validity, "rehab keys issue " + identity);
  const auto files = secure_files(dir, identity);
  if (!options.force && fs::exists(files.certificate))
    throw InputError(files.certificate + ": exists already (--force replaces it; nothing changed)");
  Ptr<X509> id_ca = load_cert(files.identity_ca);
  Ptr<EVP_PKEY> id_ca_key = load_key(ca_key_path(dir, "identity"));
  Ptr<X509> perm_ca = load_cert(files.permissions_ca);
  Ptr<EVP_PKEY> perm_ca_key = load_key(ca_key_path(dir, "permissions"));
  if (X509_check_private_key(id_ca.get(), id_ca_key.get()) != 1)
    fail(ca_key_path(dir, "identity") + ": not the key of " + files.identity_ca);
  if (X509_check_private_key(perm_ca.get(), perm_ca_key.get()) != 1)
    fail(ca_key_path(dir, "permissions") + ": not the key of " + files.permissions_ca);

  Ptr<EVP_PKEY> key = new_p256_key();
  Ptr<X509> cert =
      make_cert({identity, options.validity, false, options.host}, key.get(), id_ca.get(), id_ca_key.get());
  const std::string subject = subject_of(cert.get());
  const std::string permissions =
      permissions_xml(*rule, subject, options.validity.not_before, options.validity.not_after);
  make_private_dir(identity_dir(dir, identity), 0755);
  const std::string xml_path = identity_dir(dir, identity) + "/permissions.xml";
  write_file(files.private_key, key_pem(key.get()), 0600);
  write_file(files.certificate, cert_pem(cert.get()), 0644);
  write_file(xml_path, permissions, 0644);
  write_file(files.permissions, smime_sign(permissions, perm_ca.get(), perm_ca_key.get()), 0644);
  return {files.certificate, files.private_key, xml_path, files.permissions};
}

CheckReport check_keys(const std::string& dir, std::time_t now) {
  CheckReport r;
  const auto top = secure_files(dir, "");
  auto problem = [&](const std::string& file, const std::string& what) {
    r.problems.push_back({file, what});
  };
  auto rel = [&](const std::string& path) { return fs::path(path).lexically_relative(dir).string(); };

  // The two CAs: readable, self-signed CA certificates, in their validity; their keys, where present.
  auto load_ca = [&](const std::string& path, const char* which) -> Ptr<X509> {
    Ptr<X509> ca;
    try {
      ca = load_cert(path);
    } catch (const InputError& e) {
      problem(path, std::string(which) + " CA certificate missing or unreadable (" + e.what() + ")");
      return nullptr;
    }
    Ptr<X509_STORE> store = store_of(ca.get(), now);
    Ptr<X509_STORE_CTX> ctx(X509_STORE_CTX_new());
    if (!ctx || X509_STORE_CTX_init(ctx.get(), store.get(), ca.get(), nullptr) != 1) fail("out of memory");
    if (X509_verify_cert(ctx.get()) != 1 || X509_check_ca(ca.get()) == 0) {
      problem(path, std::string("not a valid ") + which + " CA certificate now: " +
                        X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())));
    } else {
      r.ok.push_back(rel(path) + ": " + subject_of(ca.get()) + ", valid until " +
                     xml_time(asn1_to_time(X509_get0_notAfter(ca.get()))) + " UTC, " + fingerprint(ca.get()));
    }
    const std::string key_path = ca_key_path(dir, which);
    if (fs::exists(key_path)) {
      if (const std::string m = file_mode_problem(key_path); !m.empty()) problem(key_path, m);
      try {
        Ptr<EVP_PKEY> key = load_key(key_path);
        if (X509_check_private_key(ca.get(), key.get()) != 1) {
          (void)openssl_error();
          problem(key_path, "not the key of " + path);
        }
      } catch (const InputError& e) {
        problem(key_path, e.what());
      }
    }
    return ca;
  };
  Ptr<X509> id_ca = load_ca(top.identity_ca, "identity");
  Ptr<X509> perm_ca = load_ca(top.permissions_ca, "permissions");

  if (perm_ca) {
    const Verified g = smime_verify(top.governance, perm_ca.get(), now);
    if (!g.ok)
      problem(top.governance, "governance " + g.why);
    else if (g.content.find("<allow_unauthenticated_participants>false") == std::string::npos)
      problem(top.governance, "the governance admits unauthenticated participants");
    else
      r.ok.push_back(rel(top.governance) + ": signed by the permissions CA");
  }

  std::error_code ec;
  const std::string ids = dir + "/identities";
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(ids, ec))
    if (e.is_directory()) names.push_back(e.path().filename().string());
  if (ec) problem(ids, "cannot be listed (" + ec.message() + ")");
  std::sort(names.begin(), names.end());
  if (!ec && names.empty()) problem(ids, "no identity issued yet (rehab keys issue DIR NAME)");
  for (const std::string& name : names) {
    const auto f = secure_files(dir, name);
    if (find_identity(name) == nullptr)
      problem(identity_dir(dir, name),
              "'" + name + "' is not an identity of the access table (" + identity_names() + ")");
    Ptr<X509> cert;
    try {
      cert = load_cert(f.certificate);
    } catch (const InputError& e) {
      problem(f.certificate, e.what());
      continue;
    }
    const std::string subject = subject_of(cert.get());
    if (subject != "CN=" + name)
      problem(f.certificate, "subject " + subject + " is not CN=" + name + " (the folder's identity)");
    bool cert_ok = false;
    if (id_ca) {
      Ptr<X509_STORE> store = store_of(id_ca.get(), now);
      Ptr<X509_STORE_CTX> ctx(X509_STORE_CTX_new());
      if (!ctx || X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr) != 1)
        fail("out of memory");
      if (X509_verify_cert(ctx.get()) != 1) {
        const int err = X509_STORE_CTX_get_error(ctx.get());
        std::string why = X509_verify_cert_error_string(err);
        if (err == X509_V_ERR_CERT_HAS_EXPIRED)
          why += " (on " + xml_time(asn1_to_time(X509_get0_notAfter(cert.get()))) + " UTC)";
        if (err == X509_V_ERR_CERT_NOT_YET_VALID)
          why += " (from " + xml_time(asn1_to_time(X509_get0_notBefore(cert.get()))) + " UTC)";
        if (err == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY || err == X509_V_ERR_CERT_SIGNATURE_FAILURE)
          why += ": not issued by this rig's identity CA";
        problem(f.certificate, "refused: " + why);
      } else {
        cert_ok = true;
      }
    }
    if (const std::string m = file_mode_problem(f.private_key); !m.empty()) {
      problem(f.private_key, m);
    } else {
      try {
        Ptr<EVP_PKEY> key = load_key(f.private_key);
        if (X509_check_private_key(cert.get(), key.get()) != 1) {
          (void)openssl_error();
          problem(f.private_key, "not the key of " + f.certificate);
        }
      } catch (const InputError& e) {
        problem(f.private_key, e.what());
      }
    }
    bool perm_ok = false;
    if (perm_ca) {
      const Verified p = smime_verify(f.permissions, perm_ca.get(), now);
      if (!p.ok) {
        problem(f.permissions, "permissions " + p.why);
      } else {
        const std::string grant_subject = element(p.content, "subject_name");
        const std::string before = element(p.content, "not_before"), after = element(p.content, "not_after");
        if (grant_subject != subject) {
          problem(f.permissions, "grant for '" + grant_subject + "', but the certificate is " + subject);
        } else if (after.empty() || before.empty()) {
          problem(f.permissions, "no validity in the grant");
        } else if (parse_utc_time(after, f.permissions) < now) {
          problem(f.permissions, "permissions expired on " + after + " UTC");
        } else if (parse_utc_time(before, f.permissions) > now) {
          problem(f.permissions, "permissions not valid before " + before + " UTC");
        } else {
          perm_ok = true;
        }
      }
    }
    if (cert_ok && perm_ok)
      r.ok.push_back(rel(identity_dir(dir, name)) + ": " + subject + ", valid until " +
                     xml_time(asn1_to_time(X509_get0_notAfter(cert.get()))) + " UTC, permissions signed");
  }
  return r;
}

}  // namespace rehab::security
