# Settings shared by the seven virtual tests of Bao & Mao (2016); each testN.yaml extends
# this file and overrides what differs. [paper] = printed in the paper; [chosen] = not in
# the paper (or lost in the PDF), with the reasoning.

stage: ../stage.yaml
table: ../modal_table.yaml
seed: 2016                      # [chosen] any integer; same seed, same numbers bit for bit

hammer:
  model: ENDEVCO 2302-10        # [paper]
  head_mass: 100 g              # [chosen] the 2302 series is a ~100 g hammer; not in the paper
  sensitivity: 10 mV/lbf        # [paper] = 2.248 mV/N
  range: 500 lbf                # [paper] = 2224 N
  tip: rubber                   # [paper] "hammer equipped with a rubber head"
  force: 150 N                  # [chosen] a firm rubber-tip hit on a 200 kg machine
  force_cv: 0.15                # [chosen] hit-to-hit scatter of a practised operator
  position_std: 1 mm            # [chosen] aiming scatter at a marked point
  double_hit_probability: 0.05  # [chosen] ~1 in 20 hits bounces on a light structure
  double_hit_delay: "[2, 8] ms" # [chosen] rebound after the first contact ends
  double_hit_ratio: [0.1, 0.5]  # [chosen] rebound amplitude / first amplitude
  overload_probability: 0.03    # [chosen] too-hard hits that clip the response range
  overload_factor: 4            # [chosen] such a hit is ~4x the nominal force

sensor:
  model: CA-YD-117              # overridden per test [paper Table 1]
  transverse_angle: 30 deg      # [chosen] direction of the 5 % transverse axis in the mounting plane
  amplifier_gain: 0.1 mV/pC     # [chosen] charge amplifier: 5 mV/(m/s^2) with CA-YD-117
  amplifier_range: 10 V         # [chosen] output saturation of a laboratory charge amplifier (+-10 V);
                                #   above it the hit is rejected as an amplifier overload
  added_mass: true              # the sensor's 15 g / 50 g load the structure [paper masses]

acquisition:
  bandwidth: 1600 Hz            # [chosen] covers Table 2 (to 1003 Hz); LMS fs = 2.56 x bandwidth = 4096 Hz
  resolution: 0.5 Hz            # [paper] -> 2 s records, 3200 lines, 8192 samples
  adc_bits: 24                  # [chosen] LMS SCADAS-class ADC
  force_range: auto             # Testlab-style autorange from trial hits
  response_range: auto
  autorange_headroom: 2         # [chosen] range = 2 x the largest trial-hit peak, next 1-2-5 step
  trigger_level: 10 N           # [chosen] ~7 % of a nominal hit, well above the noise floor
  pretrigger: 10 ms             # [chosen] Testlab default-like pretrigger
  runs: 4                       # [paper] each test repeated 4 times
  hits_per_run: 20              # [paper] 20 averages
  max_hits_per_run: 60          # [chosen] give up a run after this many hits

noise:
  force: 0.01 N                 # [chosen] rms floor of the force channel (~22 uV at 2.25 mV/N), white to Nyquist
  response: 0.003 m/s^2         # [chosen] rms floor of the response channel, white to Nyquist (0-2048 Hz)

processing:
  force_window: 50 ms           # [chosen] from record start: pretrigger + pulse + 40 ms, so the
                                #   anti-alias filter's ringing (1e-3 of the peak 10 ms on) is kept
  force_taper: 2 ms             # [chosen] cosine taper after the force window
  exponential_tau: 0.5 s        # [chosen] Testlab-style exponential window (ends at 1.8 %)
  exponential_on_force: true    # the same exponential on the force keeps H1 exact (pole shift only)
  min_frequency: 20 Hz          # [chosen] below the table's first mode
  max_frequency: 1100 Hz        # [chosen] above the table's last mode
  prominence_db: 3              # [chosen] a peak must stand 3 dB above its surroundings
  min_coherence: 0.9            # [chosen] peaks with poorer coherence are not trusted
  method: polymax               # [chosen] wide-band pLSCF with stabilization and automatic selection
                                #   (docs/identification.md); "peaks" is the paper's peak picking
  max_order: 60                 # [chosen] highest pLSCF model order of the stabilization diagram
  double_hit_threshold: 0.075   # [chosen] a second (smoothed) force lobe above 7.5 % of the first rejects
                                #   the hit: above the filter ringing of every tip, below the 10 % rebounds
