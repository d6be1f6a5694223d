// Error channel and text files of the CLI.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <new>
#include <sstream>

#include "cli_common.hpp"
#include "needle/io/io_error.hpp"

namespace needle::cli {

int RunGuarded(bool json, const std::function<int()>& body) {
  Status status = Status::kInvalidInput;
  std::string message;
  try {
    return body();
  } catch (const CliError& e) {
    status = e.status;
    message = e.what();
  } catch (const IoError& e) {
    message = e.what();
  } catch (const std::invalid_argument& e) {
    message = e.what();
  } catch (const nlohmann::json::exception& e) {
    message = std::string("malformed JSON: ") + e.what();
  } catch (const std::bad_alloc&) {
    message = "out of memory: the input asks for more memory than this machine has "
              "(a map's --bounds / --resolution, a trajectory's duration or a flight's --settle)";
  } catch (const std::exception& e) {
    message = std::string("internal error: ") + e.what();
  }
  message = ValidUtf8(message);
  spdlog::error("{}", message);
  if (json) std::printf("%s\n", JsonText(ErrorSummary(status, message)).c_str());
  return ExitCodeFor(status);
}

nlohmann::json ParseJson(const std::string& text, const std::string& name) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for 1e999
    throw CliError(Status::kInvalidInput, "'" + name + "' is not valid JSON: " + e.what());
  }
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw CliError(Status::kInvalidInput, "cannot write '" + path + "'");
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CliError(Status::kInvalidInput, "cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace needle::cli
