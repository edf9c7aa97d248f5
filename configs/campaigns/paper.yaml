# The paper's full test programme (Bao & Mao 2016: tests 1-7, each 4 runs x 20 hits, the
# settings of configs/tests/), plus a Monte Carlo asking how sure the picked frequencies
# are when the air-bearing stiffnesses scatter by 10 % and either sensor may be mounted.
# About 150 cases of ~0.7-1 s each: 1-2 minutes on two cores.
name: paper
description: "Bao & Mao (2016) tests 1-7 as printed, repeated, and a bearing-stiffness / sensor Monte Carlo"
# What each case's HDF5 file keeps (docs/campaigns.md, "Storage"): frf (the default for
# campaigns) keeps the FRFs, coherence, spectra, hit tables and identification but no time
# records, ~0.95 MB per test3 case of 4 x 20 hits; full adds the time records (~9.8 MB,
# what `hammerlab run` writes); summary keeps the summary and peak tables only (~0.1 MB).
store: frf
studies:
  # the programme as printed: the 7 tests with the paper's 4 runs x 20 hits; 3 operators'
  # sessions each (seeds 1..3: new hit scatter and noise), to see the session-to-session spread
  - name: programme
    tests: [test1, test2, test3, test4, test5, test6, test7]
    sweep:
      repeats: 3
  # Monte Carlo: 20 draws shared by all 7 tests (common random numbers)
  - name: stiffness_sensor_mc
    tests: [test1, test2, test3, test4, test5, test6, test7]
    sweep:
      random:
        draws: 20
        seed: 2016
        parameters:
          # [chosen] 10 % (1 sigma) about the paper's stiffnesses (75, 66, 100 N/um), the
          # scatter of the air gap and supply pressure of a production bearing
          stage.bearings.coarse_vertical.stiffness: {distribution: normal, mean: 75 N/um, std: 10 %}
          stage.bearings.coarse_horizontal.stiffness: {distribution: normal, mean: 66 N/um, std: 10 %}
          stage.bearings.air_foot.stiffness: {distribution: normal, mean: 100 N/um, std: 10 %}
          # either accelerometer of the paper's Table 1 (15 g or 50 g on the structure)
          sensor.model: {distribution: choice, values: [CA-YD-106, CA-YD-117]}
          # a new hammering session per draw
          seed: {distribution: uniform, low: 1, high: 1000000, integer: true}
