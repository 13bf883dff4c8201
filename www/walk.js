// @ts-check
// The guided walk's texts (teach.js shows them): one entry per step of the run, in the order the
// pipeline works. Each names the stage view it shows (the "Show" list's value), a short paragraph in
// the project's own words, the equation it implements (docs/METHOD.md restates each), what the next
// step takes from it with the run's own counts ({points}, {templates}, {hits}, {searched}, {scored},
// {verified}, {reported}: Detector.walkCounts()), and the paper's section.
// Data only: no code here but the export.

/** @type {{id: string, title: string, view: string, text: string, equation: string, next: string, paper: string}[]} */
export const WALK = [
  {
    id: "edges",
    title: "1. The photo becomes edges",
    view: "edges",
    text: "The model has no colours or texture, only shape, so the photo is compared with it through edges: "
      + "Canny's detector (thresholds set from the photo's own gradients) marks where brightness changes sharply.",
    equation: "edge where |∇I| is a local maximum across the edge and above the thresholds",
    next: "Every later stage reads edges; wood grain and fabric make many of them that no model explains.",
    paper: "§3.1",
  },
  {
    id: "inhibited-edges",
    title: "2. Texture is suppressed",
    view: "inhibited-edges",
    text: "Surround inhibition removes edges that sit inside a dense field of other edges (grain, a rug, leaves) "
      + "and keeps an outline that has one side clear: what remains is what an object's outline looks like.",
    equation: "keep an edge pixel when its gradient beats the mean gradient of its surround by a margin",
    next: "This map is what the detectors, the candidates' scores and the refinement read.",
    paper: "§3.1",
  },
  {
    id: "hog",
    title: "3. Edges become HOG cells",
    view: "hog",
    text: "The edge map is cut into 8-pixel cells, and each cell records how much edge runs in each of nine "
      + "directions (a histogram of oriented gradients). The glyphs draw each cell's strongest directions.",
    equation: "Φ(x) = the HOG cells of the edge map in the window around x, at every level of a pyramid",
    next: "Each 3D point's detector is a template over these cells, run over every place and scale.",
    paper: "§3.1, Eq. 2",
  },
  {
    id: "hits",
    title: "4. Detectors for 3D points fire",
    view: "hits",
    text: "The model gives {points} 3D interest points (corners, junctions). For each point and each of a few "
      + "viewpoints, the model is rendered and the edge patch around the point becomes an LDA detector: "
      + "{templates} templates, trained here at load, no photos needed. They fired {hits} times on this photo; "
      + "most hits are wrong, a few are right.",
    equation: "β_i = Σ⁻¹ (Φ_i − μ)   (Eq. 3);   a hit where β_iᵀ Φ(x) > α   (Eq. 2)",
    next: "These {hits} hits become {searched} candidate poses.",
    paper: "§3.1, Eqs. 2–3, Fig. 6",
  },
  {
    id: "candidates",
    title: "5. RANSAC proposes poses",
    view: "candidates",
    text: "From each seed viewpoint, RANSAC takes a hit, predicts where the other points should be, gathers the "
      + "hits that agree and solves for the pose that lays the points on them (least squares, then "
      + "Levenberg–Marquardt). {searched} candidate poses came out; the outlines are the best scored.",
    equation: "D(P, c) = Σ_i ‖π(P, X_i) − x_{c_i}‖ + Σ_l |line distances|   (Eq. 4)",
    next: "A cheap screening keeps the most promising; {scored} of them get the full score.",
    paper: "§3.2, Algorithm 1, Eq. 4, Fig. 7",
  },
  {
    id: "distance",
    title: "6. The chamfer term: edges laid over edges",
    view: "distance",
    text: "For each candidate the model is rendered at its pose. The chamfer term asks how far each rendered "
      + "edge pixel is from the photo's nearest edge (this heat map: dark is near) and the other way round.",
    equation: "mean_a min(d(a, B), τ) + mean_b min(d(b, A), τ),  τ ∈ {10, 25, 50, ∞}   (Eq. 8)",
    next: "With the HOG, region and texture terms it makes G(P), the global part of the score.",
    paper: "§3.3, Eq. 8",
  },
  {
    id: "superpixels",
    title: "7. The region term: does the outline follow the photo's regions?",
    view: "superpixels",
    text: "The photo is split into superpixels, regions of similar colour. A right pose's silhouette is made of "
      + "whole regions; a wrong one cuts through them.",
    equation: "|R_P| / Σ_j |R_j| over the superpixels with |R_P ∩ R_j| > 0.1 |R_j|   (Eq. 7)",
    next: "The texture term compares the LBP codes just inside and just outside the outline.",
    paper: "§3.3, Eq. 7",
  },
  {
    id: "lbp",
    title: "8. The texture term",
    view: "lbp",
    text: "Each pixel's local binary pattern says whether its neighbours are brighter or darker. A true outline "
      + "separates two textures, so the histograms of the codes on its two sides differ.",
    equation: "χ²(h_inside, h_outside) of LBP histograms in bands along the outline",
    next: "All the terms are weighed together; the {scored} scored candidates are refined and verified.",
    paper: "§3.3",
  },
  {
    id: "result",
    title: "9. Refined, verified, reported",
    view: "result",
    text: "The best candidates are refined on the photo's edges (each rendered edge pixel pulled to the photo "
      + "edge along its normal) and verified by a learnt score over all the terms: {verified} were verified, "
      + "{reported} reported after removing near-duplicates. The score by term below shows why the best won.",
    equation: "S(P, c) = L(P, c) + w_Dᵀ D(P, c) + w_Gᵀ G(P)   (Eq. 1)",
    next: "With the pose known, the photo can be read in 3D: surface normals, and the object from another side.",
    paper: "§3, Eq. 1, Fig. 5",
  },
  {
    id: "normals",
    title: "10. What a fine pose gives: the object in 3D",
    view: "normals",
    text: "An exact model at an exact pose gives each pixel of the object a surface normal and a depth, and lets "
      + "the photo's pixels be laid on the model as texture to see it from a new angle (the novel view).",
    equation: "n(x) = R · n_model(X(x))",
    next: "That is the whole run. Move the pose sliders to see how the score of any pose breaks down.",
    paper: "§5, Fig. 9",
  },
];
