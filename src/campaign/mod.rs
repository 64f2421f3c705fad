//! Monte Carlo campaigns (spec, sampling, runner, output). PLACEHOLDER: being written.
