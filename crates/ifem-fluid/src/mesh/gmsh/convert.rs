//! From Gmsh tags to the tet4 [`Mesh`]: compact node numbering in tag order, orientation and
//! degeneracy of the tetrahedra, and the node sets of the physical surface groups.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use super::Parse;
use super::sections::RawFile;
use crate::element::ElementKind;
use crate::mesh::Mesh;

impl RawFile {
    /// Builds the mesh; returns it with the number of reoriented tetrahedra.
    pub(super) fn into_mesh(self) -> Parse<(Mesh, usize)> {
        if self.tets.is_empty() {
            return Err("no 4-node tetrahedra (Gmsh element type 4) in the file".into());
        }
        // compact numbering of the nodes used by tetrahedra, in tag order
        let mut used: Vec<u64> = self.tets.iter().flat_map(|(_, n)| n.iter().copied()).collect();
        used.sort_unstable();
        used.dedup();
        let mut index = HashMap::with_capacity(used.len());
        let mut nodes = Vec::with_capacity(used.len());
        for (i, &tag) in used.iter().enumerate() {
            let Some(&p) = self.nodes.get(&tag) else {
                let tet = self.tets.iter().find(|(_, n)| n.contains(&tag)).map_or(0, |t| t.0);
                return Err(format!(
                    "tetrahedron {tet} references node {tag}, which `$Nodes` does not define"
                ));
            };
            index.insert(tag, i);
            nodes.push(p);
        }
        let mut connectivity = Vec::with_capacity(4 * self.tets.len());
        let mut reoriented = 0;
        for (tag, n) in &self.tets {
            let mut c = n.map(|t| index[&t]);
            let x = c.map(|i| nodes[i]);
            let e = |a: usize| [x[a][0] - x[0][0], x[a][1] - x[0][1], x[a][2] - x[0][2]];
            let (e1, e2, e3) = (e(1), e(2), e(3));
            let six_v = e1[0] * (e2[1] * e3[2] - e2[2] * e3[1]) - e1[1] * (e2[0] * e3[2] - e2[2] * e3[0])
                + e1[2] * (e2[0] * e3[1] - e2[1] * e3[0]);
            let len2 = |a: usize, b: usize| (0..3).map(|d| (x[a][d] - x[b][d]).powi(2)).sum::<f64>();
            let longest = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
                .iter()
                .map(|&(a, b)| len2(a, b))
                .fold(0.0, f64::max);
            if !six_v.is_finite() || six_v.abs() <= 6e-12 * longest.powf(1.5) {
                return Err(format!("tetrahedron {tag} is degenerate (volume {:.3e} µm³)", six_v / 6.0));
            }
            if six_v < 0.0 {
                c.swap(1, 2);
                reoriented += 1;
            }
            connectivity.extend_from_slice(&c);
        }
        // node sets of the physical surface groups
        let group_name = |tag: i32| {
            self.physical_names.get(&(2, tag)).cloned().unwrap_or_else(|| format!("physical_{tag}"))
        };
        let mut sets: BTreeMap<String, (i32, BTreeSet<usize>)> = BTreeMap::new();
        let named = self.physical_names.keys().filter(|k| k.0 == 2).map(|k| k.1);
        for tag in named.chain(self.surface_groups.values().flatten().copied()) {
            sets.entry(group_name(tag)).or_insert((tag, BTreeSet::new()));
        }
        for el in &self.surface_elements {
            let Some(groups) = self.surface_groups.get(&el.entity) else { continue };
            if el.element_type != 2 && el.element_type != 3 {
                return Err(format!(
                    "surface entity {} of physical group `{}` holds element type {}; \
                     only 3-node triangles and 4-node quadrangles fit a linear tetrahedral mesh",
                    el.entity,
                    group_name(groups[0]),
                    el.element_type
                ));
            }
            for &t in &el.nodes {
                if !self.nodes.contains_key(&t) {
                    return Err(format!(
                        "a surface element of entity {} references node {t}, which `$Nodes` does not define",
                        el.entity
                    ));
                }
            }
            for &tag in groups {
                let set = &mut sets.entry(group_name(tag)).or_insert((tag, BTreeSet::new())).1;
                set.extend(el.nodes.iter().filter_map(|t| index.get(t).copied()));
            }
        }
        let mut node_sets = BTreeMap::new();
        for (name, (tag, set)) in sets {
            if set.is_empty() {
                return Err(format!(
                    "physical surface `{name}` (tag {tag}) has no node on the tetrahedral mesh"
                ));
            }
            node_sets.insert(name, set.into_iter().collect());
        }
        Ok((Mesh { nodes, kind: ElementKind::Tet4, connectivity, node_sets }, reoriented))
    }
}
