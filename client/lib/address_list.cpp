#include "lib/address_list.h"

#include <algorithm>

#include "sigmad/error.h"

namespace sigmad::client {
namespace {

std::string Trim(const std::string& text) {
  const std::size_t begin = text.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  const std::size_t end = text.find_last_not_of(" \t");
  return text.substr(begin, end - begin + 1);
}

[[noreturn]] void Fail(const std::string& text, const std::string& why) {
  throw InvalidArgumentError("invalid address list '" + text + "': " + why +
                             " (expected host:port[,host:port...], e.g. " +
                             "sigmad-0.sigmad:7474,sigmad-1.sigmad:7474)");
}

}  // namespace

std::vector<Address> ParseAddressList(const std::string& text) {
  if (Trim(text).empty()) Fail(text, "no address");
  std::vector<Address> addresses;
  std::vector<std::string> names;
  std::size_t begin = 0;
  for (std::size_t entry = 1;; ++entry) {
    const std::size_t comma = text.find(',', begin);
    const std::string item = Trim(text.substr(
        begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (item.empty())
      Fail(text, "entry " + std::to_string(entry) + " is empty");
    Address address = ParseAddress(item);
    const std::string name = address.ToString();
    if (std::find(names.begin(), names.end(), name) != names.end()) {
      Fail(text, "entry " + std::to_string(entry) + " repeats " + name);
    }
    names.push_back(name);
    addresses.push_back(std::move(address));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return addresses;
}

std::vector<std::string> AddressNames(const std::vector<Address>& addresses) {
  std::vector<std::string> names;
  for (const Address& a : addresses) names.push_back(a.ToString());
  return names;
}

}  // namespace sigmad::client
