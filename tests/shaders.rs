//! The kernels without an adapter: every assembled kernel is parsed and validated by naga,
//! and what it shares with Rust (struct layouts, workgroup size, bindings) is compared with
//! the Rust definitions in `engine::gpu::layout`. Runs on every machine.

use brittle::engine::gpu::kernels::{storage_buffers_needed, Extent, KernelId};
use brittle::engine::gpu::layout::{self, Binding, WORKGROUP};

fn module(k: KernelId) -> naga::Module {
    let src = k.source();
    naga::front::wgsl::parse_str(&src)
        .unwrap_or_else(|e| panic!("{}: {}", k.name(), e.emit_to_string(&src)))
}

#[test]
fn every_kernel_parses_and_validates() {
    for k in KernelId::ALL {
        let r = k.reflect().unwrap_or_else(|e| panic!("{}: {e}", k.name()));
        assert_eq!(r.entry_point, "main", "{}", k.name());
        let expected = if k.extent() == Extent::Single {
            [1, 1, 1]
        } else {
            [WORKGROUP, 1, 1]
        };
        assert_eq!(r.workgroup_size, expected, "{}", k.name());
        assert!(!r.bindings.is_empty(), "{}", k.name());
    }
}

#[test]
fn struct_layouts_match_the_rust_types() {
    for k in KernelId::ALL {
        let m = module(k);
        for layout::StructLayout { name, size, fields } in layout::struct_layouts() {
            let (_, ty) = m
                .types
                .iter()
                .find(|(_, t)| t.name.as_deref() == Some(name))
                .unwrap_or_else(|| panic!("{}: no struct {name}", k.name()));
            let naga::TypeInner::Struct { members, span } = &ty.inner else {
                panic!("{name} is not a struct");
            };
            assert_eq!(*span as usize, size, "{}: size of {name}", k.name());
            let got: Vec<(String, usize)> = members
                .iter()
                .map(|mb| (mb.name.clone().unwrap_or_default(), mb.offset as usize))
                .collect();
            let want: Vec<(String, usize)> =
                fields.iter().map(|(f, o)| (f.to_string(), *o)).collect();
            assert_eq!(got, want, "{}: fields of {name}", k.name());
        }
    }
}

#[test]
fn the_gather_binds_the_most_storage_buffers_and_the_count_is_derived() {
    let need = storage_buffers_needed().unwrap();
    let gather = KernelId::Gather.reflect().unwrap();
    assert_eq!(need, gather.storage_buffers);
    // The uniforms are not storage buffers: all but those two of the gather's bindings
    // are.
    assert!(gather.bindings.contains(&Binding::Params));
    assert!(gather.bindings.contains(&Binding::Window));
    assert_eq!(gather.storage_buffers as usize, gather.bindings.len() - 2);
    // More than the 10 the engine used to claim: an adapter with 10 or 11 must be refused.
    assert!(need > 10, "{need}");
}

#[test]
fn kernels_use_only_what_they_need() {
    let uses = |k: KernelId| KernelId::reflect(k).unwrap().bindings;
    // The advance kernel touches the counter and the break list's dispatch only.
    assert_eq!(
        uses(KernelId::AdvanceStep),
        vec![Binding::Ctrl, Binding::BreakArgs]
    );
    // Only the kernels that run per window read the window: the step counter, the
    // break list's dispatch and the grips' sum are one of a batch.
    for k in KernelId::ALL {
        let windowed = !matches!(k, KernelId::AdvanceStep | KernelId::GripSum);
        assert_eq!(uses(k).contains(&Binding::Window), windowed, "{}", k.name());
    }
    // Only the kernels that drift record the impact velocities.
    for k in KernelId::ALL {
        let drifts = matches!(
            k,
            KernelId::KickDrift | KernelId::Gather | KernelId::GatherSingleClass
        );
        assert_eq!(uses(k).contains(&Binding::ExtV), drifts, "{}", k.name());
        // A projectile's contact forces are added where the forces are gathered.
        let gathers = matches!(k, KernelId::Gather | KernelId::GatherSingleClass);
        assert_eq!(uses(k).contains(&Binding::Contact), gathers, "{}", k.name());
    }
}

#[test]
fn the_prelude_carries_the_rust_constants() {
    let m = module(KernelId::Energy);
    for (name, value) in layout::constants() {
        let (_, c) = m
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no constant {name}"));
        match m.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => assert_eq!(v, value, "{name}"),
            ref e => panic!("{name}: {e:?}"),
        }
    }
}

/// The FCC kernels: parsed and validated by naga, one entry point of `WG` invocations,
/// their uniform structs laid out as the Rust types, and every binding at the number and
/// with the access `FccKernel::bindings` (the host's layouts) gives it.
#[test]
fn fcc_kernels_validate_and_match_their_rust_layouts() {
    use brittle::engine::gpu::fcc::layout::{
        self as fl, Access, FccKernel, FccParams, FccStepParams, FccWindow,
    };
    use std::mem::{offset_of, size_of};
    for k in FccKernel::ALL {
        let src = k.source();
        let m = naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|e| panic!("{}: {}", k.name(), e.emit_to_string(&src)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&m)
        .unwrap_or_else(|e| panic!("{}: {e:?}", k.name()));
        assert_eq!(m.entry_points.len(), 1);
        assert_eq!(m.entry_points[0].name, "main");
        assert_eq!(m.entry_points[0].workgroup_size, [fl::WORKGROUP, 1, 1]);
        let layout = |name: &str| {
            let (_, ty) = m
                .types
                .iter()
                .find(|(_, t)| t.name.as_deref() == Some(name))
                .unwrap_or_else(|| panic!("{}: no struct {name}", k.name()));
            let naga::TypeInner::Struct { members, span } = &ty.inner else {
                panic!("{name} is not a struct");
            };
            let offsets: Vec<usize> = members.iter().map(|mb| mb.offset as usize).collect();
            (*span as usize, offsets)
        };
        let want = vec![
            offset_of!(FccParams, sizes),
            offset_of!(FccParams, law),
            offset_of!(FccParams, vectors),
            offset_of!(FccParams, offsets),
            offset_of!(FccParams, flags),
        ];
        assert_eq!(layout("FccParams"), (size_of::<FccParams>(), want));
        let (span, offsets) = layout("FccStepParams");
        assert_eq!(span, size_of::<FccStepParams>());
        let want = vec![
            offset_of!(FccStepParams, next),
            offset_of!(FccStepParams, drift),
            offset_of!(FccStepParams, ext_row),
            offset_of!(FccStepParams, axis),
            offset_of!(FccStepParams, from_rest),
            offset_of!(FccStepParams, n_grips),
            offset_of!(FccStepParams, damping),
            offset_of!(FccStepParams, pad),
            offset_of!(FccStepParams, travel),
            offset_of!(FccStepParams, grip_v),
        ];
        assert_eq!(offsets, want);
        let (span, offsets) = layout("FccWindow");
        assert_eq!(span, size_of::<FccWindow>());
        let want = vec![
            offset_of!(FccWindow, p_begin),
            offset_of!(FccWindow, p_end),
            offset_of!(FccWindow, g_begin),
            offset_of!(FccWindow, g_end),
            offset_of!(FccWindow, u_base),
            offset_of!(FccWindow, l_base),
            offset_of!(FccWindow, c_base),
            offset_of!(FccWindow, stride),
            offset_of!(FccWindow, layer),
            offset_of!(FccWindow, pad),
            offset_of!(FccWindow, pad) + 4,
            offset_of!(FccWindow, pad) + 8,
        ];
        assert_eq!(offsets, want);
        // Group 0 as the host binds it; group 1 the step's uniform and the window's.
        let mut got = Vec::new();
        for (_, g) in m.global_variables.iter() {
            let Some(b) = &g.binding else { continue };
            let access = match g.space {
                naga::AddressSpace::Uniform => Access::Uniform,
                naga::AddressSpace::Storage { access } => {
                    if access.contains(naga::StorageAccess::STORE) {
                        Access::ReadWrite
                    } else {
                        Access::Read
                    }
                }
                other => panic!("{}: binding in {other:?}", k.name()),
            };
            got.push((b.group, b.binding, access));
        }
        got.sort_by_key(|&(g, b, _)| (g, b));
        let mut want: Vec<(u32, u32, Access)> = k
            .bindings()
            .iter()
            .map(|&(name, a)| (0, fl::binding(name), a))
            .collect();
        // Every kernel's group 1: the step's uniform and the window's.
        want.extend([(1, 0, Access::Uniform), (1, 1, Access::Uniform)]);
        want.sort_by_key(|&(g, b, _)| (g, b));
        assert_eq!(got, want, "{}", k.name());
    }
}
