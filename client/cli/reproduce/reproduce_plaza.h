// `sigmactl reproduce --plaza`: what learning buys on a real robot (issue
// 11): train on the first 60 % of Plaza1's windows, test on the rest and on
// Plaza2, each model also on each whole run.
#pragma once

#include <string>

namespace sigmad::cli {

struct PlazaReproduceFlags {
  std::string data;  // the Plaza files' folder (RunChosen: DataDir's)
  std::string out = "reproduce";
  int window = 500;
  int iterations = 20;
  int threads = 0;
  bool json = false;
};

int RunReproducePlaza(const PlazaReproduceFlags& flags);

}  // namespace sigmad::cli
