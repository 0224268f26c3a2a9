#pragma once
// A CSV file written row by row beside a run report (the twin's truth, the localization's
// estimate): opened with its header, each row checked, the first failure kept as a message.

#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>

namespace kestrel::agent::sim {

class CsvLog {
 public:
  // Opens path for writing (replacing it) and writes header (without its newline); what names
  // the file in messages ("the truth log").
  CsvLog(const std::string& path, const std::string& what, const std::string& header)
      : path_(path), what_(what), out_(path, std::ios::trunc) {
    if (!out_) {
      error_ = "cannot write " + what_ + " " + path + ": " + std::strerror(errno);
      return;
    }
    out_ << header << "\n";
    ok_ = true;
  }

  // Appends one formatted row of n characters, its newline included.
  void WriteRow(const char* row, int n) {
    if (!ok_ || n <= 0) return;
    out_.write(row, n);
    ++rows_;
    if (!out_) {
      ok_ = false;
      error_ =
          "writing " + what_ + " " + path_ + " failed after " + std::to_string(rows_) + " rows";
    }
  }

  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  const std::string& path() const { return path_; }
  uint64_t rows() const { return rows_; }

 private:
  std::string path_;
  std::string what_;
  std::ofstream out_;
  bool ok_ = false;
  std::string error_;
  uint64_t rows_ = 0;
};

}  // namespace kestrel::agent::sim
