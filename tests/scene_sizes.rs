//! The standard scenes' `size()` (checked arithmetic before generating) agrees with what the
//! generators produce, and overflows are reported as `None`.

use stiff::scene::library::{
    hanging_cloth, jelly_cube, oscillator_bank, stiff_chain, BankOptions, ChainOptions, ClothOptions, JellyOptions,
};
use stiff::scene::{ForceSpec, SceneFile, SceneSize};

fn size_of(scene: &SceneFile) -> SceneSize {
    let springs = scene
        .forces
        .iter()
        .map(|f| match f {
            ForceSpec::Springs(s) => s.springs.len(),
            ForceSpec::ZeroLengthSprings(s) => s.springs.len(),
            ForceSpec::Anchors(a) => a.anchors.len(),
            _ => 0,
        })
        .sum();
    SceneSize { particles: scene.particles.len(), springs }
}

#[test]
fn sizes_match_the_generated_scenes() {
    for n in [2, 3, 7] {
        let cloth = ClothOptions::default().n(n);
        assert_eq!(cloth.size(), Some(size_of(&hanging_cloth(&cloth))), "cloth {n}");
        let chain = ChainOptions::default().n(n);
        assert_eq!(chain.size(), Some(size_of(&stiff_chain(&chain))), "chain {n}");
        let jelly = JellyOptions::default().m(n);
        assert_eq!(jelly.size(), Some(size_of(&jelly_cube(&jelly))), "jelly {n}");
        let bank = BankOptions::default().n(n);
        assert_eq!(bank.size(), Some(size_of(&oscillator_bank(&bank))), "bank {n}");
    }
}

#[test]
fn overflowing_sizes_are_none_and_huge_ones_do_not_fit() {
    assert_eq!(ClothOptions::default().n(1 << 32).size(), None);
    assert_eq!(JellyOptions::default().m(1 << 22).size(), None);
    let big = ClothOptions::default().n(100_000).size().unwrap();
    assert!(big.check(Some(24 << 30)).is_err());
    let chain = ChainOptions::default().n(usize::MAX).size().unwrap();
    assert!(chain.check(Some(u64::MAX - 1)).is_err());
}
