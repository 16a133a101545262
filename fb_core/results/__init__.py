"""Results bundles: a profile's finished runs packed into one file and imported into another
run store without training (``fb_core.results.bundle``). Below the experiments, the trainer
and the analysis in the layout: a bundle reads the store and the figures' run lists
(experiments), the trainer's version (train.config) and the spectral page's singular values
(analysis.models); none of those imports it."""
