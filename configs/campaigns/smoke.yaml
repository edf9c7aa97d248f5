# A quick campaign to check the campaign machinery end to end (well under a minute on two
# workers): short tests (1 run of 3 hits instead of the paper's 4 x 20) of test 3.
name: smoke
description: "test 3, short runs: sensor x stage position grid, and a bearing-stiffness Monte Carlo"
# What each case's HDF5 file keeps (docs/campaigns.md, "Storage"): frf (the default for
# campaigns) keeps the FRFs, coherence, spectra, hit tables and identification but no time
# records, ~0.95 MB per test3 case of 4 x 20 hits; full adds the time records (~9.8 MB,
# what `hammerlab run` writes); summary keeps the summary and peak tables only (~0.1 MB).
store: frf
studies:
  - name: sensor_position
    tests: [test3]
    set:
      acquisition.runs: 2
      acquisition.hits_per_run: 3
    sweep:
      grid:
        sensor.model: [CA-YD-106, CA-YD-117]
        pose.x: [-100 mm, 100 mm]
  - name: stiffness_mc
    tests: [test3]
    set:
      acquisition.runs: 2
      acquisition.hits_per_run: 3
    sweep:
      random:
        draws: 4
        seed: 6
        parameters:
          # +-10 % (1 sigma) on the vertical coarse-bearing stiffness of the paper (75 N/um)
          stage.bearings.coarse_vertical.stiffness: {distribution: normal, mean: 75 N/um, std: 10 %}
