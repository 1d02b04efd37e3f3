// apply_security (participant_security.cpp): the DDS-Security properties of a key directory on a
// participant's QoS, and a clear error naming the file that is missing, before Fast DDS is asked.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <filesystem>
#include <map>

#include "rehab/components/dds.hpp"
#include "rehab/components/secure_dir.hpp"
#include "rehab/core/error.hpp"
#include "rehab/security/keys.hpp"

namespace rehab::components {
namespace {

namespace fs = std::filesystem;

std::map<std::string, std::string> properties(const eprosima::fastdds::dds::DomainParticipantQos& qos) {
  std::map<std::string, std::string> m;
  for (const auto& p : qos.properties().properties()) m[p.name()] = p.value();
  return m;
}

TEST(ParticipantSecurity, PlainLeavesTheQosAlone) {
  eprosima::fastdds::dds::DomainParticipantQos qos;
  const std::size_t before = qos.properties().properties().size();
  apply_security({}, qos);
  EXPECT_EQ(qos.properties().properties().size(), before);
}

TEST(ParticipantSecurity, BuiltinPluginsWithTheIdentitysFiles) {
  const fs::path dir = fs::temp_directory_path() / ("rehab_participant_security_" + std::to_string(getpid()));
  fs::remove_all(dir);
  security::init_keys(dir.string(), {});
  security::issue_identity(dir.string(), "mapper", {});
  eprosima::fastdds::dds::DomainParticipantQos qos;
  apply_security(ParticipantSettings::secured(dir.string(), "mapper"), qos);
  const auto p = properties(qos);
  const SecureFiles f = secure_files(dir.string(), "mapper");
  EXPECT_EQ(p.at("dds.sec.auth.plugin"), "builtin.PKI-DH");
  EXPECT_EQ(p.at("dds.sec.access.plugin"), "builtin.Access-Permissions");
  EXPECT_EQ(p.at("dds.sec.crypto.plugin"), "builtin.AES-GCM-GMAC");
  EXPECT_EQ(p.at("dds.sec.auth.builtin.PKI-DH.identity_ca"), "file://" + f.identity_ca);
  EXPECT_EQ(p.at("dds.sec.auth.builtin.PKI-DH.identity_certificate"), "file://" + f.certificate);
  EXPECT_EQ(p.at("dds.sec.auth.builtin.PKI-DH.private_key"), "file://" + f.private_key);
  EXPECT_EQ(p.at("dds.sec.access.builtin.Access-Permissions.permissions_ca"), "file://" + f.permissions_ca);
  EXPECT_EQ(p.at("dds.sec.access.builtin.Access-Permissions.governance"), "file://" + f.governance);
  EXPECT_EQ(p.at("dds.sec.access.builtin.Access-Permissions.permissions"), "file://" + f.permissions);

  // An identity not issued into the directory: the error names its certificate.
  eprosima::fastdds::dds::DomainParticipantQos other;
  try {
    apply_security(ParticipantSettings::secured(dir.string(), "recorder"), other);
    FAIL() << "no error for a missing identity";
  } catch (const InputError& e) {
    EXPECT_NE(
        std::string(e.what()).find("the identity certificate " +
                                   secure_files(dir.string(), "recorder").certificate + " cannot be read"),
        std::string::npos)
        << e.what();
  }
  EXPECT_THROW(apply_security(ParticipantSettings::secured(dir.string(), ""), other), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rehab::components
