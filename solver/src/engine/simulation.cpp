// firn::Simulation, the API: every call goes to the engine (engine.hpp).
#include "engine.hpp"

namespace firn {

Simulation::Simulation(SimulationConfig config) : engine_(std::make_unique<detail::Engine>(std::move(config))) {}
Simulation::~Simulation() = default;

const SimulationConfig& Simulation::config() const { return engine_->config_; }
double Simulation::timestep() { return engine_->timestep(); }
bool Simulation::timestep_fixed() const { return engine_->timestep_fixed_; }
ParticleStore& Simulation::particles() { return engine_->particles_; }
const ParticleStore& Simulation::particles() const { return engine_->particles_; }
MaterialTable& Simulation::materials() { return engine_->materials_; }
const MaterialTable& Simulation::materials() const { return engine_->materials_; }

void Simulation::set_contact_law(std::unique_ptr<ContactLaw> law) { engine_->set_contact_law(std::move(law)); }
const ContactLaw* Simulation::contact_law() const { return engine_->law_.get(); }
void Simulation::set_bond_law(std::unique_ptr<BondLaw> law) { engine_->bond_law_ = std::move(law); }
const BondLaw* Simulation::bond_law() const { return engine_->bond_law_.get(); }
std::size_t Simulation::add_bonds(const std::vector<Index>& group, double distance, const BondParameters& parameters) {
  return engine_->add_bonds(group, distance, parameters);
}
std::size_t Simulation::add_bonds_within(const std::vector<Index>& group, double factor,
                                         const BondParameters& parameters) {
  return engine_->add_bonds(group, 0.0, parameters, factor);
}
const BondStore& Simulation::bonds() const { return engine_->bonds_; }
std::vector<int> Simulation::intact_bond_count() const { return engine_->intact_bond_count(); }

Index Simulation::add_wall(Wall wall) { return engine_->add_wall(std::move(wall)); }
std::vector<Wall>& Simulation::walls() { return engine_->walls_; }
const std::vector<Wall>& Simulation::walls() const { return engine_->walls_; }
Index Simulation::add_sink(Sink sink) { return engine_->add_sink(std::move(sink)); }
const std::vector<Sink>& Simulation::sinks() const { return engine_->sinks_; }
Index Simulation::add_insertion(Insertion insertion) { return engine_->add_insertion(std::move(insertion)); }
const std::vector<Insertion>& Simulation::insertions() const { return engine_->insertions_; }
Index Simulation::add_tool(Tool tool) { return engine_->add_tool(std::move(tool)); }
std::vector<Tool>& Simulation::tools() { return engine_->tools_; }
const std::vector<Tool>& Simulation::tools() const { return engine_->tools_; }

void Simulation::prepare() { engine_->prepare(); }
TimeStepReport Simulation::time_step_report() const { return engine_->time_step_report(); }
void Simulation::step() { engine_->run_steps(1); }
void Simulation::run_steps(std::int64_t n) { engine_->run_steps(n); }
void Simulation::run_reference_steps(std::int64_t n) { engine_->run_reference_steps(n); }

double Simulation::time() const { return engine_->time_; }
std::int64_t Simulation::step_count() const { return engine_->step_; }
const StepStats& Simulation::stats() const { return engine_->stats_; }
int Simulation::threads() const { return engine_->threads_; }
double Simulation::kinetic_energy() const { return engine_->kinetic_energy(); }
double Simulation::gravity_potential() const { return engine_->gravity_potential(); }
double Simulation::max_speed() const { return engine_->max_speed(); }
const NeighborList& Simulation::neighbors() const { return engine_->neighbors_; }
const ParticleStore* Simulation::last_good_state() const {
  return engine_->last_good_step_ >= 0 ? &engine_->last_good_ : nullptr;
}
std::int64_t Simulation::last_good_step() const { return engine_->last_good_step_; }
double Simulation::last_good_time() const { return engine_->last_good_time_; }
const double* Simulation::pair_history(std::size_t k) const { return engine_->pair_history(k); }

int Simulation::rank() const { return engine_->dist_rank(); }
int Simulation::ranks() const { return engine_->dist_ranks(); }
std::size_t Simulation::particle_count() const { return engine_->count_over_ranks(detail::Engine::Count::particles); }
std::size_t Simulation::contact_count() const { return engine_->count_over_ranks(detail::Engine::Count::contacts); }
std::size_t Simulation::intact_bonds() const { return engine_->count_over_ranks(detail::Engine::Count::intact_bonds); }
std::size_t Simulation::bond_count() const { return engine_->count_over_ranks(detail::Engine::Count::bonds); }
bool Simulation::find_particle(std::int64_t id, ParticleView& out) const { return engine_->find_particle(id, out); }
std::vector<Simulation::ParticleRow> Simulation::particles_in(const PackingRegion& region) const {
  return engine_->particles_in(region);
}
ParticleStore Simulation::owned_particles(std::vector<int>* intact) const { return engine_->owned_particles(intact); }
BondStore Simulation::owned_bonds() const { return engine_->owned_bonds(); }
void Simulation::sum_tool_triangle_forces() { engine_->sum_tool_triangle_forces(); }

void Simulation::write_state(StateWriter& out) const { engine_->write_state(out); }
void Simulation::read_state(StateReader& in) { engine_->read_state(in); }

}  // namespace firn
