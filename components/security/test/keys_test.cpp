// rehab::security keys: init, issue and check on real files (OpenSSL), every refusal `rehab keys check`
// must name: expired, not yet valid, another rig's CA, tampered permissions, a grant for another subject, a
// private key readable by others.
#include "rehab/security/keys.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "rehab/components/secure_dir.hpp"
#include "rehab/core/error.hpp"
#include "rehab/security/access_table.hpp"

namespace rehab::security {
namespace {

namespace fs = std::filesystem;
using rehab::components::secure_files;

class KeysTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("rehab_keys_test_" + std::to_string(getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
    dir_ = (root_ / "keys").string();
  }
  void TearDown() override { fs::remove_all(root_); }

  static std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  static void spit(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
  // The problems of `dir` as "file: problem" lines.
  static std::string problems(const std::string& dir) {
    std::string s;
    for (const Finding& f : check_keys(dir, std::time(nullptr)).problems)
      s += f.file + ": " + f.problem + "\n";
    return s;
  }

  fs::path root_;
  std::string dir_;
};

TEST_F(KeysTest, InitIssueCheckIsClean) {
  init_keys(dir_, {});
  for (const IdentityRule& r : identity_rules()) issue_identity(dir_, r.name, {});
  const CheckReport report = check_keys(dir_, std::time(nullptr));
  EXPECT_TRUE(report.problems.empty()) << problems(dir_);
  EXPECT_EQ(report.ok.size(), 3 + identity_rules().size());  // 2 CAs, governance, identities
  const auto f = secure_files(dir_, "mapper");
  EXPECT_EQ(certificate_subject(f.certificate), "CN=mapper");
  struct stat st {};
  ASSERT_EQ(stat(f.private_key.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  ASSERT_EQ(stat((dir_ + "/private/identity_ca.key.pem").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  // The permissions say what the table says: the mapper publishes setpoints, and not the arm stream.
  const std::string xml = slurp(fs::path(f.permissions).replace_extension(".xml").string());
  const std::size_t pub = xml.find("<publish>"), sub = xml.find("<subscribe>");
  ASSERT_NE(pub, std::string::npos);
  ASSERT_NE(sub, std::string::npos);
  EXPECT_NE(xml.substr(pub, sub - pub).find("rt/rehab/leg/setpoints"), std::string::npos);
  EXPECT_EQ(xml.substr(pub, sub - pub).find("rt/rehab/arm/joint_states"), std::string::npos);
  EXPECT_NE(xml.find("<subject_name>CN=mapper</subject_name>"), std::string::npos);
  // The signed governance carries the rules.
  EXPECT_NE(slurp(f.governance).find("<allow_unauthenticated_participants>false"), std::string::npos);
}

TEST_F(KeysTest, RecorderPublishesNothing) {
  const IdentityRule* r = find_identity("recorder");
  ASSERT_NE(r, nullptr);
  EXPECT_TRUE(r->publish.empty());
  EXPECT_EQ(permissions_xml(*r, "CN=recorder", 0, 1).find("<publish>"), std::string::npos);
  // Only the sensor bridge publishes the arm stream; only the mapper the setpoints.
  for (const IdentityRule& rule : identity_rules()) {
    for (const std::string& t : rule.publish) {
      if (t == "rt/rehab/arm/joint_states") {
        EXPECT_EQ(rule.name, "sensor_bridge");
      }
      if (t == "rt/rehab/leg/setpoints") {
        EXPECT_EQ(rule.name, "mapper");
      }
      if (t == "rt/rehab/lifecycle/command") {
        EXPECT_TRUE(rule.name == "operator" || rule.name == "console") << rule.name;
      }
    }
  }
}

TEST_F(KeysTest, InitTwiceAndIssueOverRefused) {
  init_keys(dir_, {});
  EXPECT_THROW(init_keys(dir_, {}), InputError);
  issue_identity(dir_, "mapper", {});
  const std::string before = slurp(secure_files(dir_, "mapper").certificate);
  EXPECT_THROW(issue_identity(dir_, "mapper", {}), InputError);
  EXPECT_EQ(slurp(secure_files(dir_, "mapper").certificate), before);
  IssueOptions force;
  force.force = true;
  issue_identity(dir_, "mapper", force);
  EXPECT_NE(slurp(secure_files(dir_, "mapper").certificate), before);
  try {
    issue_identity(dir_, "intruder", {});
    FAIL() << "an identity not in the table was issued";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown identity 'intruder'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(issue_identity((root_ / "none").string(), "mapper", {}), InputError);
}

TEST_F(KeysTest, ExpiredAndNotYetValidNamed) {
  init_keys(dir_, {});
  IssueOptions expired;
  expired.validity = {parse_utc_time("2020-01-01", "t"), parse_utc_time("2021-01-01T00:00:00Z", "t")};
  issue_identity(dir_, "mapper", expired);
  IssueOptions future;
  future.validity = {parse_utc_time("2099-01-01", "t"), parse_utc_time("2100-01-01", "t")};
  issue_identity(dir_, "recorder", future);
  const std::string p = problems(dir_);
  EXPECT_NE(p.find(secure_files(dir_, "mapper").certificate + ": refused: certificate has expired"),
            std::string::npos)
      << p;
  EXPECT_NE(p.find(secure_files(dir_, "mapper").permissions + ": permissions expired"), std::string::npos)
      << p;
  EXPECT_NE(p.find(secure_files(dir_, "recorder").certificate + ": refused: certificate is not yet valid"),
            std::string::npos)
      << p;
  EXPECT_THROW(parse_utc_time("next week", "--not-after"), InputError);
  IssueOptions backwards;
  backwards.validity = {100, 50};
  EXPECT_THROW(issue_identity(dir_, "operator", backwards), InputError);
}

TEST_F(KeysTest, ForeignCaNamed) {
  init_keys(dir_, {});
  const std::string other = (root_ / "other").string();
  init_keys(other, {"other-rig", validity_for_days(10)});
  issue_identity(other, "mapper", {});
  // The other rig's mapper identity copied into this rig's directory.
  fs::copy(rehab::components::identity_dir(other, "mapper"), rehab::components::identity_dir(dir_, "mapper"));
  const std::string p = problems(dir_);
  EXPECT_NE(p.find(secure_files(dir_, "mapper").certificate + ": refused: "), std::string::npos) << p;
  EXPECT_NE(p.find("not issued by this rig's identity CA"), std::string::npos) << p;
  EXPECT_NE(p.find(secure_files(dir_, "mapper").permissions + ": permissions signature not valid"),
            std::string::npos)
      << p;
}

TEST_F(KeysTest, TamperedPermissionsAndWrongSubjectNamed) {
  init_keys(dir_, {});
  issue_identity(dir_, "operator", {});
  issue_identity(dir_, "mapper", {});
  issue_identity(dir_, "recorder", {});
  // The operator grants itself the setpoints in the signed document: the signature no longer holds.
  const auto op = secure_files(dir_, "operator");
  std::string signed_text = slurp(op.permissions);
  const std::size_t at = signed_text.find("<topic>rt/rehab/lifecycle/command</topic>");
  ASSERT_NE(at, std::string::npos);
  signed_text.insert(at, "<topic>rt/rehab/leg/setpoints</topic>");
  spit(op.permissions, signed_text);
  // The recorder runs with the mapper's (validly signed) permissions: a grant for another subject.
  fs::copy_file(secure_files(dir_, "mapper").permissions, secure_files(dir_, "recorder").permissions,
                fs::copy_options::overwrite_existing);
  const std::string p = problems(dir_);
  EXPECT_NE(p.find(op.permissions + ": permissions signature not valid"), std::string::npos) << p;
  EXPECT_NE(p.find(secure_files(dir_, "recorder").permissions +
                   ": grant for 'CN=mapper', but the certificate is CN=recorder"),
            std::string::npos)
      << p;
  EXPECT_EQ(p.find(secure_files(dir_, "mapper").permissions), std::string::npos) << p;
}

TEST_F(KeysTest, ReadableKeyAndMissingFilesNamed) {
  init_keys(dir_, {});
  issue_identity(dir_, "mapper", {});
  const auto f = secure_files(dir_, "mapper");
  ASSERT_EQ(chmod(f.private_key.c_str(), 0644), 0);
  fs::remove(f.governance);
  const std::string p = problems(dir_);
  EXPECT_NE(p.find(f.private_key + ": a private key readable by others (mode 0644"), std::string::npos) << p;
  EXPECT_NE(p.find(f.governance + ": governance cannot be read"), std::string::npos) << p;
  EXPECT_FALSE(check_keys((root_ / "nothing").string(), std::time(nullptr)).problems.empty());
}

}  // namespace
}  // namespace rehab::security
