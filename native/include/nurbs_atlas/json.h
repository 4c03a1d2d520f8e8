#pragma once
/// \file json.h
/// A small streaming JSON writer (no dependency) for reports and model dumps.

#include <sstream>
#include <string>
#include <vector>

namespace nurbs_atlas {

class JsonWriter {
public:
    JsonWriter& beginObject();
    JsonWriter& endObject();
    JsonWriter& beginArray();
    JsonWriter& endArray();
    JsonWriter& key(const std::string& k);
    JsonWriter& value(const std::string& s);
    JsonWriter& value(const char* s) { return value(std::string(s)); }
    JsonWriter& value(double x);  ///< non-finite numbers are written as null
    JsonWriter& value(int x);
    JsonWriter& value(long x);
    JsonWriter& value(std::size_t x) { return value(static_cast<long>(x)); }
    JsonWriter& value(bool b);
    JsonWriter& null();
    template <class T>
    JsonWriter& field(const std::string& k, const T& v) { key(k); return value(v); }
    JsonWriter& array(const std::vector<double>& xs);
    std::string str() const { return out_.str(); }

private:
    void separate();
    std::ostringstream out_;
    std::vector<bool> first_;  // per open container: no element written yet
    bool afterKey_ = false;
};

std::string jsonEscape(const std::string& s);

}  // namespace nurbs_atlas
