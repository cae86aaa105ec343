#include "racecar_mcl/core/param_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "racecar_mcl/core/localizer_options.h"

namespace racecar_mcl::core {
namespace {

struct Inner {
  double gain = 0.5;
  bool on = true;
};
struct Outer {
  int count = 3;
  std::string mode = "a";
  Inner inner;
};

const ParamTable<Inner>& InnerParams() {
  static const ParamTable<Inner> t(
      "Inner", {param::Number("gain", &Inner::gain, AboveUpTo(0.0, 1.0), "m", "a gain")
                    .Reconfigurable()
                    .Alias("old_gain"),
                param::Flag("on", &Inner::on, "a switch")});
  return t;
}

ParamTable<Outer> OuterParams() {
  ParamTable<Outer> t("Outer", {param::Integer("count", &Outer::count, Between(1, 10), "", "n"),
                                param::Text("mode", &Outer::mode, {"a", "b"}, "a choice")});
  t.Include(&Outer::inner, InnerParams());
  return t;
}

void ExpectRefused(const std::string& yaml, const std::string& mentions) {
  Outer o;
  try {
    OuterParams().Load(YamlParams::FromText(yaml, "test"), &o);
    ADD_FAILURE() << yaml << " was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(mentions), std::string::npos) << yaml << ": " << e.what();
  }
}

TEST(ParamTable, LoadsNestedMembersAndKeepsDefaultsOfWhatIsMissing) {
  Outer o;
  std::vector<std::string> aliases;
  OuterParams().Load(YamlParams::FromText("count: 7\ngain: 0.25\n", "test"), &o, &aliases);
  EXPECT_EQ(o.count, 7);
  EXPECT_DOUBLE_EQ(o.inner.gain, 0.25);
  EXPECT_EQ(o.mode, "a");
  EXPECT_TRUE(o.inner.on);
  EXPECT_TRUE(aliases.empty());
  // The defaults come from the struct, the group from the component's table.
  const std::vector<ParamInfo> infos = OuterParams().Infos();
  ASSERT_EQ(infos.size(), 4u);
  EXPECT_EQ(std::get<double>(infos[2].default_value), 0.5);
  EXPECT_EQ(infos[2].group, "Inner");
  EXPECT_TRUE(infos[2].reconfigurable);
}

TEST(ParamTable, ReadsAnAliasAndSaysSo) {
  Outer o;
  std::vector<std::string> aliases;
  OuterParams().Load(YamlParams::FromText("old_gain: 0.75\n", "test"), &o, &aliases);
  EXPECT_DOUBLE_EQ(o.inner.gain, 0.75);
  ASSERT_EQ(aliases.size(), 1u);
  EXPECT_EQ(aliases[0], "old_gain -> gain");
}

TEST(ParamTable, RefusesWrongTypesRangesAndChoicesNamingTheParameter) {
  ExpectRefused("count: 11", "count in test must be [1, 10]");
  ExpectRefused("count: 2.5", "count in test has the wrong type");
  ExpectRefused("gain: 0.0", "gain in test must be (0, 1] [m]");
  ExpectRefused("gain: .nan", "gain in test");  // YAML's NaN: refused as not a number
  ExpectRefused("gain: \"high\"", "gain in test has the wrong type");
  ExpectRefused("mode: c", "mode in test is 'c', expected one of a, b");
  ExpectRefused("on: 3", "on in test has the wrong type");
}

TEST(ParamTable, RefusesANameTwice) {
  EXPECT_THROW(ParamTable<Inner>("x", {param::Flag("on", &Inner::on, ""),
                                       param::Number("on", &Inner::gain, Any(), "", "")}),
               std::logic_error);
  EXPECT_THROW(ParamTable<Inner>(
                   "x", {param::Flag("old_gain", &Inner::on, ""),
                         param::Number("gain", &Inner::gain, Any(), "", "").Alias("old_gain")}),
               std::logic_error);
}

TEST(ParamTable, CheckOptionsHoldsAStructToItsTable) {
  Outer o;
  EXPECT_NO_THROW(CheckOptions(OuterParams(), o));
  o.inner.gain = 2.0;
  EXPECT_THROW(CheckOptions(OuterParams(), o), std::invalid_argument);
}

TEST(ParamTable, ValuesRoundTripThroughFormatValueAndYaml) {
  // Every localizer parameter's default, written as yaml and read back, is the default again.
  std::string yaml;
  for (const auto& [name, value] : LocalizerParams().Values(LocalizerOptions{})) {
    yaml += name + ": " + FormatValue(value) + "\n";
  }
  LocalizerOptions o;
  o.filter.particles = 17;  // overwritten by the default
  LocalizerParams().Load(YamlParams::FromText(yaml, "defaults"), &o);
  const auto back = LocalizerParams().Values(o);
  const auto defaults = LocalizerParams().Values(LocalizerOptions{});
  ASSERT_EQ(back.size(), defaults.size());
  for (size_t k = 0; k < back.size(); ++k) {
    EXPECT_EQ(back[k].second, defaults[k].second) << back[k].first;
  }
}

// Four layers, each over the one before: file, overrides file, command line, --set.
TEST(LoadLocalizerOptions, LayersTheOverridesFileBetweenTheFileAndTheCommandLine) {
  const std::string dir = ::testing::TempDir();
  const std::string base = dir + "/layers_base.yaml", over = dir + "/layers_over.yaml";
  {
    std::FILE* f = std::fopen(base.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("alpha1: 0.3\nalpha2: 0.3\nalpha3: 0.3\nalpha4: 0.3\n", f);
    std::fclose(f);
    f = std::fopen(over.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("alpha2: 0.2\nalpha3: 0.2\nalpha4: 0.2\n", f);
    std::fclose(f);
  }
  LocalizerOptions o;
  LoadLocalizerOptions(base, over, "{alpha3: 0.1, alpha4: 0.1}", "{alpha4: 0.05}", &o);
  EXPECT_DOUBLE_EQ(o.motion.alpha1, 0.3);   // the file only
  EXPECT_DOUBLE_EQ(o.motion.alpha2, 0.2);   // the overrides file over it
  EXPECT_DOUBLE_EQ(o.motion.alpha3, 0.1);   // the command line over both
  EXPECT_DOUBLE_EQ(o.motion.alpha4, 0.05);  // --set over everything
  LocalizerOptions no_overrides;
  LoadLocalizerOptions(base, "", "", "", &no_overrides);
  EXPECT_DOUBLE_EQ(no_overrides.motion.alpha2, 0.3);
  EXPECT_THROW(LoadLocalizerOptions(base, dir + "/absent.yaml", "", "", &o), std::runtime_error);
}

TEST(UnknownParams, NamesWhatNoTableHas) {
  const YamlParams p = YamlParams::FromText("count: 2\nold_gain: 0.5\ncuont: 3\n", "test");
  const auto unknown = UnknownParams(p, {OuterParams().Infos()});
  ASSERT_EQ(unknown.size(), 1u);
  EXPECT_EQ(unknown[0], "cuont");
}

TEST(ParamRange, DescribesAndContains) {
  EXPECT_EQ(Between(0, 1).Describe(), "[0, 1]");
  EXPECT_EQ(AboveUpTo(0, 1).Describe(), "(0, 1]");
  EXPECT_EQ(AtLeast(0).Describe(), ">= 0");
  EXPECT_EQ(Above(0).Describe(), "> 0");
  EXPECT_EQ(Any().Describe(), "any");
  EXPECT_FALSE(AboveUpTo(0, 1).Contains(0.0));
  EXPECT_TRUE(AboveUpTo(0, 1).Contains(1.0));
  EXPECT_FALSE(Inside(0, 1).Contains(1.0));
  EXPECT_FALSE(Any().Contains(std::nan("")));
}

}  // namespace
}  // namespace racecar_mcl::core
