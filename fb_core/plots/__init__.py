"""One function per paper figure, each returning a matplotlib Figure (no files written, no
state kept): notebooks, the CLI and tests call the same function. Shared style in
``fb_core.plots.style``."""

#: How a return figure's random floor is described under it: the committed floor of each (env, k)
#: (fb_core.experiments.design.random_floors; fb_core.plots.continuous.FLOOR_TEXT).
FLOOR_CAPTION = (
    "the black tick outlined in white, its light band the interval: the random floor of that k, "
    "random actions held k steps, 2,000 episodes, 95 % Wilson interval (where a run's map and k have no "
    "committed floor, a dashed tick: the run's own random actions on its 50 evaluation episodes)"
)

#: What each figure function plots, for the caption under it in the book (the book adds the
#: profile, the runs and seeds found in the data and what the interval is).
CAPTIONS = {
    "return_ablations": "Final episodic return on Four-Rooms against the action repeat k: (a) on the default "
    "slice of gamma and d, (b) for several embedding dimensions d, (c) for several nominal "
    "discounts gamma; dots are the seeds; " + FLOOR_CAPTION + ".",
    "bellman_ablations": "Bellman error at the end of training: (a) against d at k = 1, (b) against gamma at "
    "k = 1, (c) against k on the default slice; dots are the seeds.",
    "spectral_continuous": "Spectrum of the learned F B^T at the end of training: the normalised singular values "
    "per k (seed mean), then its stable rank and normalised spectral entropy against k (default "
    "slice) and against gamma (k = 1).",
    "heatmaps": "Mean final episodic return over (a) k x d at the default gamma and (b) k x gamma at the default d, "
    "on one perceptually ordered colour scale (viridis), each cell's mean written in it; each panel keeps "
    "the rows and columns it trained, a hatched cell was not trained in this profile. A cell has no place "
    "for a random floor: the floor of "
    "each k (random actions held k steps, 2,000 episodes, 95 % Wilson interval) is in the data table and "
    "on the return figure.",
    "ablations_extra": "(a) Final return with state (RBF) and image (CNN) inputs per k, " + FLOOR_CAPTION + "; (b) "
    "every trained (gamma, k) pair at the default d placed at its effective horizon "
    "1 / (1 - gamma^(1/k)), marker area proportional to its mean return (no floor there: it is in "
    "the data table).",
    "parallel_plot": "Every run as one line from its k, gamma and d (the values trained, evenly spaced, each in a "
    "box the lines enter and leave) to its final episodic return on the numeric return axis, "
    "coloured by the return (colour bar on the right); beside the return axis, on its scale, a grey "
    "tick per k with its interval as a light band: the random floor of that k, random actions held "
    "k steps, 2,000 episodes, 95 % Wilson interval.",
    "training_curves": "Mean over seeds during training, with the seed interval as a band: (a) k = 1 at the default "
    "gamma with several d, (b) k = 1 at the default d with several gamma, (c) the default gamma and "
    "d with several k; the horizontal line over a light band: the random floor of the curves' k, "
    "random actions held k steps, 2,000 episodes, 95 % Wilson interval (grey where a panel's curves "
    "share one k, else dashed in the k's colour; where a run's map and k have no committed floor, "
    "a dashed line without a band: the runs' own random actions on their 50 evaluation episodes).",
    "coverage": "Positions in a subsample of each run's replay buffer on the maze (walls grey, as on the "
    "environments page), one panel per run, with the share of free cells the training data visited.",
    "cover_continuous": "From the first seed's final FB model: the SR slice F(s0, a, z)^T B(s') from the start s0 "
    "(top, star) and Q for the goal (bottom, star), mean over the four cardinal actions, for "
    "Baseline, Low-Rank, High gamma and Temp. Abs.; each panel on its own colour scale.",
    "spectral_analysis_discrete": "Exact SR of the Four-Rooms gridworld under the uniform policy: normalised singular "
    "values of the state-action SR for several k (a) and several nominal gamma (b), and the "
    "stable rank (c) and normalised spectral entropy (d) against k, one line per nominal "
    "gamma.",
    "cover_discrete": "Exact SR row of the start state (top) and Q = M r for the reward 1 at the goal (bottom, mean "
    "over the four actions) for Baseline, Low-Rank, High gamma and Temp. Abs.; stars mark start and "
    "goal, each panel on its own colour scale.",
    "theory_bounds": "The two spectral bounds across k, one line per d: (a) the measured modulus of the (d+1)-th "
    "eigenvalue of the k-repeat chain (solid) beside the lemma's decay rate without its constant "
    "(dashed); (b) the lemma's slack, its bound over the measured value; (c) the (d+1)-th singular "
    "value of the SR (solid) and the step-1 bound (dashed).",
    "realisation_errors": "Tabular FB on the Four-Rooms gridworld: the spectral-norm error of FB's SR against the "
    "exact SR (solid) beside sigma_{d+1}(M), the error of the best rank-d approximation "
    "(dashed), against the embedding dimension d.",
    "environments": "The three mazes (walls grey) with a sample of start (green) and goal (red) pairs drawn by the "
    "reset protocol.",
    "backend_trajectories": "The same actions played from the same start in the batched torch model and in OGBench's "
    "MuJoCo environment.",
    "pixel_frames": "Pixel observations of the same ball positions: OGBench's MuJoCo render (top) and the batched "
    "renderer (bottom).",
}
