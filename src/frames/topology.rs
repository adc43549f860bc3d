use std::collections::HashSet;

use crate::force::{Contact, Obstacle};
use crate::scene::contact::ObstacleSpec;
use crate::scene::{ForceSpec, SceneFile};

/// An edge between two particles with the rest length its strain is measured against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Rest length L in m (0 for zero-length springs: their strain is reported as 0).
    pub rest_length: f64,
}

/// A contact obstacle as drawn (in 3D; 2D obstacles get z = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ObstacleShape {
    /// The plane through `point` with unit outward `normal`.
    Plane {
        /// Unit outward normal.
        normal: [f64; 3],
        /// A point of the plane.
        point: [f64; 3],
    },
    /// A sphere.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius in m.
        radius: f64,
    },
}

impl ObstacleShape {
    /// The shape of a force's obstacle.
    pub fn of<const D: usize>(o: &Obstacle<D>) -> Self {
        let lift = |p: &[f64; D]| std::array::from_fn(|r| if r < D { p[r] } else { 0.0 });
        match o {
            Obstacle::Plane { normal, offset } => {
                let n = lift(normal);
                Self::Plane { normal: n, point: n.map(|c| c * offset) }
            }
            Obstacle::Sphere { center, radius } => Self::Sphere { center: lift(center), radius: *radius },
        }
    }
}

/// What connects the particles of a frame: edges (springs), faces (cloth cells) and obstacles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameTopology {
    /// Edges, in the order of the scene's springs.
    pub edges: Vec<Edge>,
    /// Polygons, each a list of particle indices in order around it.
    pub faces: Vec<Vec<usize>>,
    /// Obstacles of contact forces.
    pub obstacles: Vec<ObstacleShape>,
}

impl FrameTopology {
    /// Edges only.
    pub fn from_edges(edges: Vec<Edge>) -> Self {
        Self { edges, ..Self::default() }
    }

    /// Adds the obstacles of a contact force.
    pub fn with_contact<const D: usize>(mut self, contact: &Contact<D>) -> Self {
        self.obstacles.extend(contact.obstacles().iter().map(ObstacleShape::of));
        self
    }

    /// The springs of a scene file as edges (rest lengths as the builder resolves them: the
    /// given one, or the initial distance; zero-length springs have L = 0), the cells of a
    /// square cloth grid as faces ([`FrameTopology::grid_faces`]), and the obstacles of its
    /// `contact` forces. Entries naming missing particles are skipped (the scene builder
    /// reports them).
    pub fn of_scene(scene: &SceneFile) -> Self {
        let n = scene.particles.len();
        let pos = |p: usize| -> [f64; 3] {
            let x = &scene.particles[p].position;
            std::array::from_fn(|r| x.get(r).copied().unwrap_or(0.0))
        };
        let distance = |i: usize, j: usize| {
            let (a, b) = (pos(i), pos(j));
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        let mut topology = Self::default();
        for force in &scene.forces {
            match force {
                ForceSpec::Springs(s) => {
                    topology.edges.extend(s.springs.iter().filter(|s| s.i < n && s.j < n).map(|s| Edge {
                        i: s.i,
                        j: s.j,
                        rest_length: s.rest_length.unwrap_or_else(|| distance(s.i, s.j)),
                    }))
                }
                ForceSpec::ZeroLengthSprings(s) => {
                    topology.edges.extend(s.springs.iter().filter(|s| s.i < n && s.j < n).map(|s| Edge {
                        i: s.i,
                        j: s.j,
                        rest_length: 0.0,
                    }))
                }
                ForceSpec::Contact(c) => {
                    for o in &c.obstacles {
                        let lift =
                            |v: &[f64]| -> [f64; 3] { std::array::from_fn(|r| v.get(r).copied().unwrap_or(0.0)) };
                        topology.obstacles.push(match o {
                            ObstacleSpec::Plane(p) => {
                                let n = lift(&p.normal);
                                let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                                ObstacleShape::Plane {
                                    normal: n.map(|c| c / l),
                                    point: p.point.as_deref().map(lift).unwrap_or([0.0; 3]),
                                }
                            }
                            ObstacleSpec::Sphere(s) => {
                                ObstacleShape::Sphere { center: lift(&s.center), radius: s.radius }
                            }
                        });
                    }
                }
                _ => {}
            }
        }
        topology.faces = Self::grid_faces(n, &topology.edges);
        topology
    }

    /// The quads of a square grid, when the particles are one: n = m² particles numbered row by
    /// row (as [`crate::scene::library::hanging_cloth`] lays them out) and every structural edge
    /// (r, c)–(r, c+1) and (r, c)–(r+1, c) present; otherwise none. Each cell is
    /// (r, c), (r, c+1), (r+1, c+1), (r+1, c).
    pub fn grid_faces(n_particles: usize, edges: &[Edge]) -> Vec<Vec<usize>> {
        let m = (n_particles as f64).sqrt().round() as usize;
        if m < 2 || m * m != n_particles {
            return Vec::new();
        }
        let set: HashSet<(usize, usize)> = edges.iter().map(|e| (e.i.min(e.j), e.i.max(e.j))).collect();
        let has = |a: usize, b: usize| set.contains(&(a.min(b), a.max(b)));
        let at = |r: usize, c: usize| r * m + c;
        for r in 0..m {
            for c in 0..m {
                if (c + 1 < m && !has(at(r, c), at(r, c + 1))) || (r + 1 < m && !has(at(r, c), at(r + 1, c))) {
                    return Vec::new();
                }
            }
        }
        (0..m - 1)
            .flat_map(|r| (0..m - 1).map(move |c| vec![at(r, c), at(r, c + 1), at(r + 1, c + 1), at(r + 1, c)]))
            .collect()
    }

    /// Strain (ℓ − L)/L of every edge at `positions` (0 where L = 0 or an endpoint is missing).
    pub fn strains(&self, positions: &[[f64; 3]]) -> Vec<f64> {
        self.edges
            .iter()
            .map(|e| match (positions.get(e.i), positions.get(e.j)) {
                (Some(a), Some(b)) if e.rest_length > 0.0 => {
                    let l = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                    (l - e.rest_length) / e.rest_length
                }
                _ => 0.0,
            })
            .collect()
    }
}
