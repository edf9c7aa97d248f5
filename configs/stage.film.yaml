# The default stage with every bearing stiffness taken from the gas-film solver
# (`hammerlab bearing`, docs/bearing.md) at the bearing's equilibrium gap, instead of the
# paper's printed figures: `hammerlab modes --config configs/stage.film.yaml` shows the effect.
# The bearing geometries behind it are partly chosen (the paper lost them), so this is a
# what-if model, not the calibrated one.
# An extension of the paper's stage (configs/stage.yaml): physics the paper does not have.
extends: stage.yaml
name: Bao & Mao (2016) dual stage, bearing stiffness from the film solver
bearings:
  coarse_vertical:
    stiffness: {solver: bearings/coarse_vertical.yaml}
  coarse_horizontal:
    stiffness: {solver: bearings/coarse_horizontal.yaml}
  air_foot:
    stiffness: {solver: bearings/air_foot.yaml}
