// The registry of plugin library kinfuse_csv_driver.
#include "kinfuse/plugin.hpp"
#include "kinfuse_csv/csv_driver.hpp"

using kinfuse::csv::CsvDriver;

KINFUSE_PLUGIN_LIBRARY(KINFUSE_PLUGIN_CLASS(CsvDriver, "csv", kSensorDriver, "1.0.0",
                                            "Wide recording CSV (t_s, <source>_<quantity>_<axis>_"
                                            "<unit> columns), units converted to SI"))
