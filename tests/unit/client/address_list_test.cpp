// Comma-separated daemon address lists: entries, canonical names and the
// errors of empty entries and repeats.
#include "lib/address_list.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sigmad/error.h"

namespace sigmad::client {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseAddressList(text);
  } catch (const InvalidArgumentError& e) {
    return e.what();
  }
  return "";
}

TEST(AddressListTest, OneAddressIsAListOfOne) {
  const std::vector<Address> list = ParseAddressList("127.0.0.1:7474");
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].ToString(), "127.0.0.1:7474");
}

TEST(AddressListTest, EntriesInOrderAndCanonical) {
  const std::vector<std::string> names =
      AddressNames(ParseAddressList("sigmad-0.sigmad:7474, :7475 ,[::1]:7476"));
  EXPECT_EQ(names, (std::vector<std::string>{"sigmad-0.sigmad:7474",
                                             "127.0.0.1:7475", "[::1]:7476"}));
}

TEST(AddressListTest, EmptyEntriesAreErrors) {
  EXPECT_NE(ErrorOf("").find("no address"), std::string::npos);
  EXPECT_NE(ErrorOf(" ").find("no address"), std::string::npos);
  EXPECT_NE(ErrorOf("a:1,,b:2").find("entry 2 is empty"), std::string::npos);
  EXPECT_NE(ErrorOf("a:1,").find("entry 2 is empty"), std::string::npos);
  EXPECT_NE(ErrorOf(",a:1").find("entry 1 is empty"), std::string::npos);
}

TEST(AddressListTest, RepeatsAreErrors) {
  EXPECT_NE(ErrorOf("a:1,b:2,a:1").find("entry 3 repeats a:1"),
            std::string::npos);
  // The same address written two ways.
  EXPECT_NE(ErrorOf(":7474,127.0.0.1:7474").find("repeats 127.0.0.1:7474"),
            std::string::npos);
}

TEST(AddressListTest, ABadEntryNamesItself) {
  const std::string error = ErrorOf("a:1,b");
  EXPECT_NE(error.find("'b'"), std::string::npos) << error;
  EXPECT_NE(error.find("missing ':port'"), std::string::npos) << error;
}

}  // namespace
}  // namespace sigmad::client
