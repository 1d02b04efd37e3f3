// `rehab keys init|issue|check DIR`: a rig's DDS-Security keys (docs/CLI.md § rehab keys, docs/DEPLOYMENT.md
// "Secure rig"). The work is rehab::security (components/security); this file is its command line.
#include <CLI/CLI.hpp>
#include <ctime>
#include <iostream>
#include <memory>

#include "cmd_rig.hpp"
#include "rehab/core/error.hpp"
#include "rehab/security/access_table.hpp"
#include "rehab/security/keys.hpp"

namespace rehab::cli {
namespace {

namespace sec = rehab::security;

// --days, or --not-before/--not-after (UTC), into a validity.
struct ValidityOptions {
  double days;
  std::string not_before;
  std::string not_after;
  void add_to(CLI::App& cmd) {
    cmd.add_option("--days", days, "valid for this many days from now")
        ->capture_default_str()
        ->check(CLI::Range(0.001, 36500.0));
    cmd.add_option("--not-before", not_before, "valid from (UTC: YYYY-MM-DD[THH:MM:SS][Z]; default now)");
    cmd.add_option("--not-after", not_after, "valid until (UTC; default now + --days)");
  }
  sec::Validity get() const {
    sec::Validity v = sec::validity_for_days(days);
    if (!not_before.empty()) v.not_before = sec::parse_utc_time(not_before, "--not-before");
    if (!not_after.empty())
      v.not_after = sec::parse_utc_time(not_after, "--not-after");
    else if (!not_before.empty())
      v.not_after = v.not_before + static_cast<std::time_t>(days * 86400.0);
    return v;
  }
};

}  // namespace

void add_keys_command(CLI::App& app) {
  auto* keys = app.add_subcommand("keys", "DDS-Security keys of a rig: CAs, identities, checks");
  keys->require_subcommand(1);

  auto* init =
      keys->add_subcommand("init", "Make the rig's identity and permissions CAs and signed governance");
  auto init_dir = std::make_shared<std::string>();
  auto init_name = std::make_shared<std::string>("rehab-rig");
  auto init_validity = std::make_shared<ValidityOptions>(ValidityOptions{3650, "", ""});
  init->add_option("dir", *init_dir, "key directory to create (or an empty one)")->required();
  init->add_option("--name", *init_name, "the rig's name in the CA subjects")->capture_default_str();
  init_validity->add_to(*init);
  init->callback([=] {
    sec::init_keys(*init_dir, {*init_name, init_validity->get()});
    std::cout << "rehab keys: CAs and governance in " << *init_dir << " (the CA keys in " << *init_dir
              << "/private: keep them off the rig computers)\n"
              << "next: rehab keys issue " << *init_dir << " NAME, NAME one of: " << sec::identity_names()
              << "\n";
  });

  auto* issue = keys->add_subcommand("issue", "Issue an identity: certificate, key and signed permissions");
  auto issue_dir = std::make_shared<std::string>();
  auto issue_name = std::make_shared<std::string>();
  auto issue_host = std::make_shared<std::string>();
  auto issue_force = std::make_shared<bool>(false);
  auto issue_validity = std::make_shared<ValidityOptions>(ValidityOptions{365, "", ""});
  issue->add_option("dir", *issue_dir, "key directory (rehab keys init)")->required();
  issue->add_option("identity", *issue_name, "identity: " + sec::identity_names())->required();
  issue->add_option("--host", *issue_host, "computer it runs on (the certificate's DNS name)");
  issue->add_flag("--force", *issue_force, "replace an identity issued before");
  issue_validity->add_to(*issue);
  issue->callback([=] {
    sec::IssueOptions o;
    o.host = *issue_host;
    o.validity = issue_validity->get();
    o.force = *issue_force;
    const auto files = sec::issue_identity(*issue_dir, *issue_name, o);
    std::cout << "rehab keys: issued " << *issue_name << " (CN=" << *issue_name << ", valid "
              << sec::xml_time(o.validity.not_before) << " to " << sec::xml_time(o.validity.not_after)
              << " UTC):\n";
    for (const std::string& f : files) std::cout << "  " << f << "\n";
    if (o.validity.not_after < std::time(nullptr))
      std::cout << "rehab keys: warning: already expired: the rig will refuse it\n";
    if (o.validity.not_before > std::time(nullptr))
      std::cout << "rehab keys: warning: not valid yet: the rig will refuse it until then\n";
  });

  auto* check = keys->add_subcommand("check", "Check a key directory: expiry, chains, signatures, subjects");
  auto check_dir = std::make_shared<std::string>();
  check->add_option("dir", *check_dir, "key directory")->required();
  check->callback([=] {
    const sec::CheckReport r = sec::check_keys(*check_dir, std::time(nullptr));
    for (const std::string& ok : r.ok) std::cout << "ok  " << ok << "\n";
    for (const sec::Finding& f : r.problems)
      std::cerr << "rehab keys check: " << f.file << ": " << f.problem << "\n";
    if (!r.problems.empty()) {
      std::cerr << "rehab keys check: " << r.problems.size() << " problem(s) in " << *check_dir << "\n";
      throw CLI::RuntimeError(1);
    }
    std::cout << "rehab keys check: " << *check_dir << " is good\n";
  });
}

}  // namespace rehab::cli
